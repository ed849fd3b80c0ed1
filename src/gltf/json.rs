//! The JSON every asset shares, built with `gltf_json`'s typed objects: the root and its
//! generator, the buffer and (compressed) its fallback, one buffer view per planned view,
//! accessors on them (plain and sparse), extras, and relative URIs.

use super::meshopt;
use super::plan::BufferPlan;
use glam::Vec3;
use gltf_json as json;
use json::accessor::{ComponentType as C, Type as T};
use json::validation::Checked::Valid;
use json::validation::USize64;
use serde::Serialize;

/// Per-component minimum and maximum of an accessor.
pub(crate) type Bounds = (Vec<f32>, Vec<f32>);

/// Per-component bounds of `values`.
#[must_use]
pub(crate) fn bounds_of(values: impl IntoIterator<Item = Vec3>) -> Bounds {
    let (lo, hi) = values.into_iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(v), hi.max(v)),
    );
    (lo.to_array().to_vec(), hi.to_array().to_vec())
}

/// An empty root naming glTF 2.0 and pagecurl as its generator.
#[must_use]
pub(crate) fn root() -> json::Root {
    json::Root {
        asset: json::Asset {
            version: "2.0".into(),
            generator: Some(format!("pagecurl {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    }
}

/// Whether a view at the start of the buffer states its `byteOffset` of 0 (glTF's default):
/// the page's file always has, the book's never has, and each keeps its own bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum ZeroOffset {
    /// `"byteOffset": 0` is written.
    Stated,
    /// It is left out.
    Omitted,
}

/// The buffer (in the file `uri` beside a `.gltf`; a `.glb`'s BIN chunk without one) and,
/// compressed, the fallback buffer that holds no data; then one buffer view per view of
/// `plan`, in its order. Returns the views' indices, in the plan's order.
pub(crate) fn views<C: Copy>(
    root: &mut json::Root,
    plan: &BufferPlan<C>,
    uri: Option<String>,
    zero: ZeroOffset,
) -> Vec<json::Index<json::buffer::View>> {
    let buffer = root.push(json::Buffer {
        byte_length: USize64(plan.len()),
        name: None,
        uri,
        extensions: None,
        extras: None,
    });
    // Compressed: the views decompressed lie in a buffer that holds no data (a GLB's must
    // not be the first, which is its BIN chunk).
    let fallback = plan.fallback_len().map(|len| {
        root.extensions_used.push(meshopt::EXTENSION.into());
        root.extensions_required.push(meshopt::EXTENSION.into());
        root.push(json::Buffer {
            byte_length: USize64(len),
            name: None,
            uri: None,
            extensions: Some(json::extensions::buffer::Buffer {
                others: extension(serde_json::json!({ "fallback": true })),
            }),
            extras: None,
        })
    });
    let offset = |at: u64| (zero == ZeroOffset::Stated || at > 0).then_some(USize64(at));
    let mut out = Vec::with_capacity(plan.views().len());
    for planned in plan.views() {
        let view = match (planned.compressed, fallback) {
            (Some(unpacked), Some(fallback)) => {
                let l = unpacked.layout;
                let mut compressed = serde_json::json!({
                    "buffer": buffer.value(),
                    "byteOffset": planned.offset,
                    "byteLength": planned.bytes,
                    "byteStride": l.stride,
                    "count": l.count,
                    "mode": l.mode.name(),
                });
                if l.filter != meshopt::Filter::None {
                    compressed["filter"] = l.filter.name().into();
                }
                json::buffer::View {
                    buffer: fallback,
                    byte_length: USize64(l.bytes()),
                    byte_offset: offset(unpacked.offset),
                    byte_stride: planned.stride.map(json::buffer::Stride),
                    name: None,
                    target: planned.target.map(Valid),
                    extensions: Some(json::extensions::buffer::View {
                        others: extension(compressed),
                    }),
                    extras: None,
                }
            }
            _ => json::buffer::View {
                buffer,
                byte_length: USize64(planned.bytes),
                byte_offset: offset(planned.offset),
                byte_stride: planned.stride.map(json::buffer::Stride),
                name: None,
                target: planned.target.map(Valid),
                extensions: None,
                extras: None,
            },
        };
        out.push(root.push(view));
    }
    out
}

/// An extension object named `EXT_meshopt_compression`, holding `value`.
fn extension(value: serde_json::Value) -> serde_json::Map<String, serde_json::Value> {
    serde_json::Map::from_iter([(meshopt::EXTENSION.to_owned(), value)])
}

/// An accessor of `count` elements at `offset` in `view`, its bounds written as the
/// shortest decimals that read back as the same `f32`.
pub(crate) fn accessor(
    root: &mut json::Root,
    view: json::Index<json::buffer::View>,
    offset: u64,
    count: usize,
    component: C,
    type_: T,
    bounds: Option<Bounds>,
) -> json::Index<json::Accessor> {
    let (min, max) = match bounds {
        Some((lo, hi)) => (Some(numbers(&lo)), Some(numbers(&hi))),
        None => (None, None),
    };
    root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: (offset > 0).then_some(USize64(offset)),
        count: USize64::from(count),
        component_type: Valid(json::accessor::GenericComponentType(component)),
        type_: Valid(type_),
        min,
        max,
        name: None,
        normalized: false,
        sparse: None,
        extensions: None,
        extras: None,
    })
}

/// A float accessor of `count` elements that is all zeros (no buffer view) but for its
/// sparse entries: their indices (32-bit when `wide`) in view `indices`, their values in
/// view `values`.
pub(crate) fn sparse_floats(
    root: &mut json::Root,
    count: usize,
    entries: usize,
    wide: bool,
    indices: json::Index<json::buffer::View>,
    values: json::Index<json::buffer::View>,
) -> json::Index<json::Accessor> {
    use json::accessor::sparse;
    let index_type = if wide { C::U32 } else { C::U16 };
    root.push(json::Accessor {
        buffer_view: None,
        byte_offset: None,
        count: USize64::from(count),
        component_type: Valid(json::accessor::GenericComponentType(C::F32)),
        type_: Valid(T::Scalar),
        min: None,
        max: None,
        name: None,
        normalized: false,
        sparse: Some(sparse::Sparse {
            count: USize64::from(entries),
            indices: sparse::Indices {
                buffer_view: indices,
                byte_offset: USize64(0),
                component_type: Valid(json::accessor::IndexComponentType(index_type)),
                extensions: None,
                extras: None,
            },
            values: sparse::Values {
                buffer_view: values,
                byte_offset: USize64(0),
                extensions: None,
                extras: None,
            },
            extensions: None,
            extras: None,
        }),
        extensions: None,
        extras: None,
    })
}

/// `values` as JSON numbers, each written as the shortest decimal that reads back as the
/// same `f32` (`0.108`, not the `0.10800000280141830` of its exact `f64` value): a glTF
/// reader takes accessor bounds as `f32`. Where reading the short form as `f64` and rounding
/// that to `f32` would not give the value back, the exact value is written.
pub(crate) fn numbers(values: &[f32]) -> json::Value {
    values
        .iter()
        .map(|&v| {
            let short: f64 = v.to_string().parse().expect("a float's own digits parse");
            json::Value::from(if short as f32 == v { short } else { f64::from(v) })
        })
        .collect()
}

/// `value` as an object's `extras`.
pub(crate) fn extras(value: &impl Serialize) -> Box<serde_json::value::RawValue> {
    serde_json::value::to_raw_value(value).expect("extras serialise")
}

/// The asset's JSON, as bytes.
pub(crate) fn to_bytes(root: &json::Root) -> Vec<u8> {
    serde_json::to_vec(root).expect("glTF JSON serialises")
}

/// Percent-encodes a file name for use as a relative URI.
pub(crate) fn uri_escape(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_the_shortest_decimals_that_read_back_as_the_same_f32() {
        let values = [
            0.108f32,
            -0.175,
            1e-7,
            3.4028235e38,
            f32::MIN_POSITIVE,
            0.0,
            -0.0,
            1.0 / 3.0,
        ];
        let json = numbers(&values);
        let text = serde_json::to_string(&json).unwrap();
        assert!(text.starts_with("[0.108,-0.175,"), "{text}");
        let back: Vec<f32> = serde_json::from_str::<Vec<f64>>(&text)
            .unwrap()
            .into_iter()
            .map(|v| v as f32)
            .collect();
        assert_eq!(back.len(), values.len());
        for (b, v) in back.iter().zip(values) {
            assert_eq!(b.to_bits(), v.to_bits(), "{text}");
        }
    }

    #[test]
    fn uri_escape_keeps_plain_names_and_escapes_the_rest() {
        for (name, uri) in [
            ("page.bin", "page.bin"),
            ("my page#1.bin", "my%20page%231.bin"),
            ("é.bin", "%C3%A9.bin"),
        ] {
            assert_eq!(uri_escape(name), uri);
        }
    }

    #[test]
    fn a_zero_offset_is_stated_or_left_out_and_compressed_views_read_from_the_fallback() {
        use super::super::plan::ViewSpec;
        let layout = super::super::meshopt::Layout {
            mode: meshopt::Mode::Attributes,
            filter: meshopt::Filter::Exponential,
            count: 2,
            stride: 4,
        };
        let specs = [
            ViewSpec::new((), 8, Some(layout)),
            ViewSpec::new((), 4, Some(layout)),
        ];
        for (zero, first) in [
            (ZeroOffset::Stated, Some(USize64(0))),
            (ZeroOffset::Omitted, None),
        ] {
            let mut r = root();
            let plan = BufferPlan::new(specs, None);
            let v = views(&mut r, &plan, None, zero);
            assert_eq!(r.buffer_views[v[0].value()].byte_offset, first);
            assert_eq!(r.buffer_views[v[1].value()].byte_offset, Some(USize64(8)));
            assert!(r.extensions_used.is_empty());
            let mut r = root();
            let plan = BufferPlan::new(specs, Some(&|_, _| 3));
            let v = views(&mut r, &plan, None, zero);
            assert_eq!(r.buffers.len(), 2);
            assert_eq!(r.extensions_required, [meshopt::EXTENSION]);
            let second = &r.buffer_views[v[1].value()];
            assert_eq!((second.buffer.value(), second.byte_length), (1, USize64(8)));
            let ext = &second.extensions.as_ref().unwrap().others[meshopt::EXTENSION];
            assert_eq!(
                (ext["byteOffset"].as_u64(), ext["byteLength"].as_u64()),
                (Some(4), Some(3))
            );
            assert_eq!(ext["filter"], "EXPONENTIAL");
        }
    }
}
