//! Frames computed in parallel and written in order.
//!
//! Exports are a stream of frames: each is computed from nothing but its index, so frames can
//! be produced on every core at once, while the bytes must reach the file in order. Frames go
//! in batches: while one batch is written (on one thread), the next is computed (on the rest).
//! Memory holds at most two batches, whatever the number of frames, and the bytes do not
//! depend on how many threads there are.

use std::ops::Range;

/// Memory one batch of produced items may take.
const BATCH_BYTES: usize = 8 << 20;

/// How many items of `item_bytes` each go in one batch: one per thread at least, to keep
/// every thread busy, and otherwise as many as fit in [`BATCH_BYTES`], up to eight per thread.
pub(crate) fn batch_len(item_bytes: usize) -> usize {
    let threads = rayon::current_num_threads();
    (BATCH_BYTES / item_bytes.max(1)).clamp(threads, 8 * threads)
}

/// Produces items `0..n` (in parallel, `batch` at a time, each with its own `S` scratch
/// space from `init`) and hands them to `consume` in index order.
///
/// `produce` errors stop the stream; so do `consume` errors.
pub(crate) fn ordered<S, T: Send, E: Send>(
    n: usize,
    batch: usize,
    init: impl Fn() -> S + Sync,
    produce: impl Fn(&mut S, usize) -> Result<T, E> + Sync,
    mut consume: impl FnMut(usize, T) -> Result<(), E> + Send,
) -> Result<(), E> {
    use rayon::prelude::*;
    let make = |range: Range<usize>| -> Result<Vec<T>, E> {
        range
            .into_par_iter()
            .map_init(&init, |s, k| produce(s, k))
            .collect()
    };
    let mut pending: Option<(Range<usize>, Vec<T>)> = None;
    let mut start = 0;
    while start < n {
        let range = start..(start + batch).min(n);
        start = range.end;
        let ready = pending.take();
        let (written, next) = rayon::join(
            || match ready {
                Some((done, items)) => done.zip(items).try_for_each(|(k, item)| consume(k, item)),
                None => Ok(()),
            },
            || make(range.clone()),
        );
        written?;
        pending = Some((range, next?));
    }
    if let Some((done, items)) = pending {
        done.zip(items).try_for_each(|(k, item)| consume(k, item))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io;

    #[test]
    fn items_arrive_in_order_whatever_the_batch() {
        for batch in [1, 2, 3, 7, 100] {
            let mut seen = Vec::new();
            ordered(
                23,
                batch,
                || (),
                |_, k| Ok::<_, io::Error>(k * k),
                |k, v| {
                    assert_eq!(v, k * k);
                    seen.push(k);
                    Ok(())
                },
            )
            .unwrap();
            assert_eq!(seen, (0..23).collect::<Vec<_>>());
        }
    }

    #[test]
    fn an_error_stops_the_stream() {
        let mut seen = 0;
        let r = ordered(
            50,
            4,
            || (),
            |_, k| {
                if k == 9 {
                    Err(io::Error::other("no"))
                } else {
                    Ok(k)
                }
            },
            |_, _| {
                seen += 1;
                Ok(())
            },
        );
        assert!(r.is_err());
        assert!(seen < 9);
    }
}
