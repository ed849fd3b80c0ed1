//! Materials and the printed images' textures: one rule for the paper, the prints and the
//! covers of every asset.
//!
//! A material is a colour, or white under a printed image (so that the image shows as it
//! is), never metallic, single-sided (a page's two faces are meshes of their own). Every
//! texture samples its image through one sampler, linear with mipmaps and clamped at the
//! edges (a print does not repeat); the image is embedded in a buffer view of a `.glb`, or a
//! file beside a `.gltf`, named by [`super::write::Companions::image`].

use super::json::uri_escape;
use crate::files::images::Image;
use gltf_json as json;
use json::validation::Checked::Valid;

/// How rough paper is (glTF `roughnessFactor`).
pub(crate) const PAPER_ROUGHNESS: f32 = 0.85;

/// A material named `name`: `color` (linear RGBA), or white under `texture`.
pub(crate) fn material(
    name: String,
    color: [f32; 4],
    texture: Option<json::Index<json::Texture>>,
    roughness: f32,
) -> json::Material {
    let color = if texture.is_some() {
        crate::format::palette::PRINTED
    } else {
        color
    };
    json::Material {
        name: Some(name),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(color),
            base_color_texture: texture.map(|index| json::texture::Info {
                index,
                tex_coord: 0,
                extensions: None,
                extras: None,
            }),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(roughness),
            ..Default::default()
        },
        double_sided: false,
        ..Default::default()
    }
}

/// Where a printed image is: in a buffer view of the asset, or in a file of this name
/// beside it.
pub(crate) enum ImageAt {
    /// Embedded, in this view.
    View(json::Index<json::buffer::View>),
    /// A file beside the asset (its name, not yet escaped).
    File(String),
}

/// The asset's textures, which share one sampler (made with the first).
#[derive(Default)]
pub(crate) struct Textures {
    sampler: Option<json::Index<json::texture::Sampler>>,
}

impl Textures {
    /// The texture of `image`, where `at` says it is, its image and texture both named
    /// `name`.
    pub(crate) fn add(
        &mut self,
        root: &mut json::Root,
        name: String,
        image: &Image,
        at: ImageAt,
    ) -> json::Index<json::Texture> {
        let sampler = *self.sampler.get_or_insert_with(|| {
            root.push(json::texture::Sampler {
                mag_filter: Some(Valid(json::texture::MagFilter::Linear)),
                min_filter: Some(Valid(json::texture::MinFilter::LinearMipmapLinear)),
                wrap_s: Valid(json::texture::WrappingMode::ClampToEdge),
                wrap_t: Valid(json::texture::WrappingMode::ClampToEdge),
                name: None,
                extensions: None,
                extras: None,
            })
        });
        let (buffer_view, uri) = match at {
            ImageAt::View(view) => (Some(view), None),
            ImageAt::File(file) => (None, Some(uri_escape(&file))),
        };
        let source = root.push(json::Image {
            buffer_view,
            mime_type: buffer_view.map(|_| json::image::MimeType(image.mime.into())),
            name: Some(name.clone()),
            uri,
            extensions: None,
            extras: None,
        });
        root.push(json::Texture {
            name: Some(name),
            sampler: Some(sampler),
            source,
            extensions: None,
            extras: None,
        })
    }
}
