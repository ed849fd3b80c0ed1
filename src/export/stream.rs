//! Frames computed in parallel and written in order.
//!
//! Exports are a stream of frames: each is computed from nothing but its index, so frames can
//! be produced on every core at once, while the bytes must reach the file in order. Frames go
//! in batches: while one batch is written (on one thread), the next is computed (on the rest).
//! Memory holds at most two batches, whatever the number of frames; how long a batch is comes
//! from the memory budget (see [`super::memory`]). The bytes do not depend on how many threads
//! there are, nor on the batches.

use super::memory::Plan;
use std::ops::Range;
use std::sync::Mutex;

/// Produces items `0..n` (in parallel, `plan.batch` at a time, each with an `S` scratch
/// space of its own while it is produced) and hands them to `consume` in index order.
///
/// Scratch spaces are made by `init` as they are first needed and reused for the rest of the
/// stream, so there are never more than items produced at once, and their memory is
/// allocated once rather than for every batch (freed and allocated again, it would stay with
/// the allocator's per-thread arenas and grow the process beyond what it uses).
///
/// `produce` errors stop the stream; so do `consume` errors. `consume` runs on the calling
/// thread (while the next batch is produced on the pool's), so what it writes into need not
/// be `Send`.
pub(crate) fn ordered<S: Send, T: Send, E: Send>(
    n: usize,
    plan: Plan,
    init: impl Fn() -> S + Sync,
    produce: impl Fn(&mut S, usize) -> Result<T, E> + Sync,
    mut consume: impl FnMut(usize, T) -> Result<(), E>,
) -> Result<(), E> {
    use rayon::prelude::*;
    let batch = plan.batch.max(1);
    let scratch: Mutex<Vec<S>> = Mutex::new(Vec::new());
    let make = |range: Range<usize>| -> Result<Vec<T>, E> {
        range
            .into_par_iter()
            .map(|k| {
                let taken = scratch.lock().unwrap_or_else(|e| e.into_inner()).pop();
                let mut s = taken.unwrap_or_else(&init);
                let item = produce(&mut s, k);
                scratch.lock().unwrap_or_else(|e| e.into_inner()).push(s);
                item
            })
            .collect()
    };
    if !plan.overlap {
        let mut start = 0;
        while start < n {
            let range = start..(start + batch).min(n);
            start = range.end;
            let items = make(range.clone())?;
            range.zip(items).try_for_each(|(k, item)| consume(k, item))?;
        }
        return Ok(());
    }
    let mut pending: Option<(Range<usize>, Vec<T>)> = None;
    let mut start = 0;
    while start < n {
        let range = start..(start + batch).min(n);
        start = range.end;
        let ready = pending.take();
        let mut next = None;
        let written = rayon::in_place_scope(|scope| {
            scope.spawn(|_| next = Some(make(range.clone())));
            match ready {
                Some((done, items)) => done.zip(items).try_for_each(|(k, item)| consume(k, item)),
                None => Ok(()),
            }
        });
        written?;
        pending = Some((range, next.expect("the scope waits for its batch")?));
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
                Plan {
                    batch,
                    overlap: batch % 2 == 1,
                    bytes: 0,
                },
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
            Plan {
                batch: 4,
                overlap: true,
                bytes: 0,
            },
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
