//! Accessors read into numbers: types, component types and strides checked against their
//! buffer views, sparse values applied, zero-filled accessors counted.

use super::*;

pub(super) fn size(value: u64, what: impl Fn() -> String) -> Fallible<usize> {
    usize::try_from(value).map_err(|_| format!("{}: {value} is too large", what()).into())
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

/// One component at `at` in `bytes`, converted as glTF says (normalized integers to [0, 1]
/// or [−1, 1]).
fn component(bytes: &[u8], at: usize, ct: ComponentType, normalized: bool) -> Option<f64> {
    let b = bytes.get(at..at.checked_add(ct.size())?)?;
    // A normalized integer divided by its largest value; signed ones clamp at -1 (glTF's
    // max(c / MAX, -1)).
    let signed = |v: f64, max: f64| if normalized { (v / max).max(-1.0) } else { v };
    let unsigned = |v: f64, max: f64| if normalized { v / max } else { v };
    Some(match ct {
        ComponentType::I8 => signed(f64::from(i8::from_le_bytes(b.try_into().ok()?)), 127.0),
        ComponentType::U8 => unsigned(f64::from(u8::from_le_bytes(b.try_into().ok()?)), 255.0),
        ComponentType::I16 => signed(f64::from(i16::from_le_bytes(b.try_into().ok()?)), 32767.0),
        ComponentType::U16 => unsigned(f64::from(u16::from_le_bytes(b.try_into().ok()?)), 65535.0),
        ComponentType::U32 => f64::from(u32::from_le_bytes(b.try_into().ok()?)),
        ComponentType::F32 => f64::from(f32::from_le_bytes(b.try_into().ok()?)),
    })
}

/// An accessor whose elements [`Asset::locate`] has checked against their data.
pub(super) struct Located<'a> {
    pub(super) acc: &'a json::Accessor,
    pub(super) ct: ComponentType,
    pub(super) dims: usize,
    pub(super) count: usize,
    /// The buffer view's bytes, the stride and the first element's offset; `None`: zeros.
    pub(super) source: Option<(&'a [u8], usize, usize)>,
    /// The elements of unfixed zero-filled accessors, this one's included.
    pub(super) zero_filled: u64,
}

impl Asset<'_> {
    pub(super) fn accessor(&self, i: usize, what: &str) -> Fallible<&json::Accessor> {
        self.root.accessors.get(i).ok_or_else(|| {
            format!(
                "{what}: accessor {i} does not exist (the file has {})",
                self.root.accessors.len()
            )
            .into()
        })
    }

    /// The elements of zero-filled accessors whose count nothing else fixes, with `acc`'s
    /// (when it is one); refused over [`MAX_ZERO_FILLED`].
    pub(super) fn zero_filled(&self, acc: &json::Accessor) -> Fallible<u64> {
        let before = self.zero_filled.get();
        if acc.buffer_view.is_some() || acc.sparse.is_none() {
            return Ok(before);
        }
        let total = before.saturating_add(acc.count.0);
        if total > MAX_ZERO_FILLED {
            return Err(format!(
                "a sparse accessor without a buffer view may have at most {MAX_ZERO_FILLED} elements (count is {}{}): no data backs them, and no other count fixes them here",
                acc.count.0,
                if before > 0 {
                    format!(", {total} with the others")
                } else {
                    String::new()
                }
            ).into());
        }
        Ok(total)
    }

    /// Where accessor `i`'s elements are, after checking its type against `want` and its
    /// count against the data that backs it; nothing is allocated. `what` names it in
    /// messages. `fixed`: the caller has checked the accessor's count against another,
    /// backed count (see the [module docs](self)), which then bounds a zero-filled accessor.
    pub(super) fn locate(&self, i: usize, want: Type, what: &str, fixed: bool) -> Fallible<Located<'_>> {
        let acc = self.accessor(i, what)?;
        let fail = |m: InspectError| m.within(format_args!("{what}: accessor {i}"));
        let Valid(t) = acc.type_ else {
            return Err(fail("unknown type".into()));
        };
        if t != want {
            return Err(fail(
                format!("type {} where {} is expected", type_name(t), type_name(want)).into(),
            ));
        }
        let Valid(json::accessor::GenericComponentType(ct)) = acc.component_type else {
            return Err(fail("unknown componentType".into()));
        };
        if acc.normalized && matches!(ct, ComponentType::U32 | ComponentType::F32) {
            return Err(fail(
                "normalized is only allowed for 8- and 16-bit integers".into(),
            ));
        }
        let dims = t.multiplicity();
        let elem = ct.size() * dims;
        let count = size(acc.count.0, || format!("{what}: accessor {i}: count"))?;
        let zero_filled = if fixed {
            self.zero_filled.get()
        } else {
            self.zero_filled(acc).map_err(fail)?
        };
        let source = match acc.buffer_view {
            Some(v) => {
                let (data, stride) = self.view(v.value()).map_err(fail)?;
                let stride = stride.unwrap_or(elem);
                if stride < elem {
                    return Err(fail(
                        format!("byteStride {stride} is less than an element ({elem} bytes)").into(),
                    ));
                }
                let start = size(acc.byte_offset.map_or(0, |o| o.0), || {
                    format!("{what}: accessor {i}: byteOffset")
                })?;
                if count > 0 {
                    let end = (count - 1)
                        .checked_mul(stride)
                        .and_then(|x| x.checked_add(start))
                        .and_then(|x| x.checked_add(elem));
                    if end.is_none_or(|e| e > data.len()) {
                        return Err(fail(format!(
                            "{count} elements of {elem} bytes (stride {stride}) from offset {start} reach past the end of buffer view {} ({} bytes)",
                            v.value(),
                            data.len()
                        ).into()));
                    }
                }
                Some((data, stride, start))
            }
            None if acc.sparse.is_some() => None,
            None => return Err(fail("has neither a bufferView nor sparse values".into())),
        };
        Ok(Located {
            acc,
            ct,
            dims,
            count,
            source,
            zero_filled,
        })
    }

    /// Accessor `i`'s elements, flattened (count × components), converted to `f64`, after
    /// [`Asset::locate`]'s checks and the memory budget's.
    pub(super) fn read(&self, i: usize, want: Type, what: &str, fixed: bool) -> Fallible<Vec<f64>> {
        let fail = |m: InspectError| m.within(format_args!("{what}: accessor {i}"));
        let located = self.locate(i, want, what, fixed)?;
        let (acc, ct, dims, count) = (located.acc, located.ct, located.dims, located.count);
        let (source, zero_filled) = (located.source, located.zero_filled);
        // The values, as `f64`, before they are allocated: a byte of data may become 8.
        measure::check_bytes(
            (count as u64).saturating_mul(dims as u64).saturating_mul(8),
            &format!("{what}: accessor {i}: {count} elements"),
        )?;
        self.zero_filled.set(zero_filled);
        let mut values = match source {
            Some((data, stride, start)) => {
                let mut values = Vec::with_capacity(count * dims);
                for k in 0..count {
                    for c in 0..dims {
                        let at = start + k * stride + c * ct.size();
                        values.push(
                            component(data, at, ct, acc.normalized)
                                .ok_or_else(|| fail("element out of range".into()))?,
                        );
                    }
                }
                values
            }
            None => vec![0.0; count * dims],
        };
        if let Some(sparse) = &acc.sparse {
            self.apply_sparse(sparse, &mut values, count, ct, acc.normalized, dims)
                .map_err(fail)?;
        }
        Ok(values)
    }

    /// Substitutes a sparse accessor's values into `values`.
    pub(super) fn apply_sparse(
        &self,
        sparse: &json::accessor::sparse::Sparse,
        values: &mut [f64],
        count: usize,
        ct: ComponentType,
        normalized: bool,
        dims: usize,
    ) -> Fallible<()> {
        let n = size(sparse.count.0, || "sparse count".into())?;
        if n > count {
            return Err(format!("sparse count {n} exceeds the accessor's count {count}").into());
        }
        let Valid(json::accessor::IndexComponentType(ict)) = sparse.indices.component_type else {
            return Err("unknown sparse index componentType".into());
        };
        if !matches!(ict, ComponentType::U8 | ComponentType::U16 | ComponentType::U32) {
            return Err("sparse indices must be unsigned integers".into());
        }
        let range = |view: usize, offset: u64, elem: usize, what: &str| -> Fallible<(&[u8], usize)> {
            let (data, _) = self.view(view)?;
            let start = size(offset, || format!("sparse {what} byteOffset"))?;
            let end = n.checked_mul(elem).and_then(|x| x.checked_add(start));
            if end.is_none_or(|e| e > data.len()) {
                return Err(format!(
                    "{n} sparse {what} of {elem} bytes from offset {start} reach past the end of buffer view {view} ({} bytes)",
                    data.len()
                ).into());
            }
            Ok((data, start))
        };
        let (index_data, index_start) = range(
            sparse.indices.buffer_view.value(),
            sparse.indices.byte_offset.0,
            ict.size(),
            "indices",
        )?;
        let elem = ct.size() * dims;
        let (value_data, value_start) = range(
            sparse.values.buffer_view.value(),
            sparse.values.byte_offset.0,
            elem,
            "values",
        )?;
        for j in 0..n {
            let index = component(index_data, index_start + j * ict.size(), ict, false)
                .ok_or("sparse index out of range")?;
            // Exact: an unsigned integer of at most 32 bits.
            let index = index as usize;
            if index >= count {
                return Err(format!(
                    "sparse index {index} (entry {j}) is out of range: the accessor has {count} elements"
                )
                .into());
            }
            for c in 0..dims {
                let at = value_start + j * elem + c * ct.size();
                let v = component(value_data, at, ct, normalized).ok_or("sparse value out of range")?;
                if let Some(slot) = values.get_mut(index * dims + c) {
                    *slot = v;
                }
            }
        }
        Ok(())
    }

    /// A VEC3 accessor of exactly `count` elements, as points. The count is compared
    /// before anything is read, so a zero-filled sparse accessor is never larger than the
    /// vertices. `fixed`: `count` comes from another accessor (the base POSITION), not from
    /// this one.
    pub(super) fn read_vec3(&self, i: usize, count: usize, what: &str, fixed: bool) -> Fallible<Vec<DVec3>> {
        let declared = self.accessor(i, what)?.count.0;
        if declared != count as u64 {
            return Err(
                format!("{what}: accessor {i} has {declared} elements, the vertices number {count}").into(),
            );
        }
        let values = self.read(i, Type::Vec3, what, fixed)?;
        if values.len() != 3 * count {
            return Err(format!(
                "{what}: accessor {i} has {} elements, the vertices number {count}",
                values.len() / 3
            )
            .into());
        }
        Ok(values
            .chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect())
    }
}
