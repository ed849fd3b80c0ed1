//! The leaf gap's plan and measure: which clips, pairs of leaves and instants are measured
//! within the bounds of [the module's text](super), and the gaps at them.

use super::*;

/// What one clip is measured on: its leaves moving, the pairs of consecutive leaves, the
/// instants, and the vertex visits one instant takes.
struct ClipPlan {
    clip: usize,
    movers: Vec<usize>,
    pairs: Vec<(usize, usize)>,
    instants: Vec<f64>,
    per_instant: u64,
    /// Instants (at most [`MAX_INSTANTS`]) and pairs the clip has, before the work's bound
    /// and [`MAX_PAIRS`].
    all: (usize, usize),
}

impl ClipPlan {
    fn new(clip: usize, movers: Vec<usize>, clips: &[Clip], leaves: &[Leaf]) -> ClipPlan {
        // Each channel's times are in order (checked): the runs merge in linear time.
        let mut times: Vec<f64> = clips[clip]
            .tracks()
            .flat_map(|t| t.times.iter().copied())
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut instants = times.clone();
        for w in times.windows(2) {
            instants.extend((1..=BETWEEN).map(|i| w[0] + (w[1] - w[0]) * i as f64 / (BETWEEN + 1) as f64));
        }
        drop(times);
        instants.sort_by(f64::total_cmp);
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        let mut seen = HashSet::new();
        for &m in &movers {
            for o in [m.wrapping_sub(1), m + 1] {
                if o < leaves.len() && seen.insert((m.min(o), m.max(o))) {
                    pairs.push((m.min(o), m.max(o)));
                }
            }
        }
        let instants = spread(&instants, MAX_INSTANTS);
        let all = (instants.len(), pairs.len());
        let pairs = spread(&pairs, MAX_PAIRS);
        let movers: Vec<usize> = movers
            .into_iter()
            .filter(|m| pairs.iter().any(|&(a, b)| a == *m || b == *m))
            .collect();
        let vertices = |i: usize| leaves[i].faces[0].1.vertices() as u64;
        let per_instant = movers.iter().map(|&m| vertices(m)).sum::<u64>()
            + pairs.iter().map(|&(a, b)| vertices(a) + vertices(b)).sum::<u64>();
        ClipPlan {
            clip,
            movers,
            pairs,
            instants,
            per_instant: per_instant.max(1),
            all,
        }
    }
}

/// Plays the clips that move leaves (within the bounds of the module's text) and measures the
/// gaps; what the bounds left out is noted.
pub(super) fn measure_gaps(
    leaves: &[Leaf],
    nodes: &Nodes,
    clips: &[Clip],
    paper: Option<f64>,
    notes: &mut Vec<String>,
) -> Option<LeafGap> {
    use rayon::prelude::*;
    let placing = placing(leaves, nodes);
    let moving: Vec<(usize, Vec<usize>)> = clips
        .iter()
        .enumerate()
        .map(|(i, c)| (i, moved(c, &placing)))
        .filter(|(_, m)| !m.is_empty())
        .collect();
    if moving.is_empty() {
        return None;
    }
    // Leaves lying on each other are a paper apart: twice that is always within reach.
    let reach = 2.0 * paper.unwrap_or(0.0);
    let n = moving.len();
    let picked = spread(&(0..n).collect::<Vec<_>>(), MAX_CLIPS);
    let mut plans: Vec<ClipPlan> = picked
        .iter()
        .map(|&k| ClipPlan::new(moving[k].0, moving[k].1.clone(), clips, leaves))
        .collect();
    // Every clip's first and last instants must fit: else fewer clips.
    let heaviest = plans.iter().map(|p| p.per_instant).max().unwrap_or(1);
    let most = usize::try_from(WORK / (2 * heaviest))
        .unwrap_or(usize::MAX)
        .max(1);
    if plans.len() > most {
        let keep = spread(&(0..plans.len()).collect::<Vec<_>>(), most);
        let mut all: Vec<Option<ClipPlan>> = plans.into_iter().map(Some).collect();
        plans = keep.into_iter().filter_map(|k| all[k].take()).collect();
    }
    // The work shared out: light clips in full, heavy ones at fewer instants.
    let costs: Vec<u64> = plans
        .iter()
        .map(|p| p.instants.len() as u64 * p.per_instant)
        .collect();
    for (p, share) in plans.iter_mut().zip(share(&costs, WORK)) {
        let affordable = usize::try_from(share / p.per_instant).unwrap_or(usize::MAX);
        if affordable < p.instants.len() {
            p.instants = spread(&p.instants, affordable);
        }
    }
    let thinned = plans.iter().filter(|p| p.instants.len() < p.all.0).count();
    if thinned > 0 {
        let (measured, all) = plans
            .iter()
            .filter(|p| p.instants.len() < p.all.0)
            .fold((0, 0), |(m, a), p| (m + p.instants.len(), a + p.all.0));
        notes.push(format!(
            "leaf gap: {thinned} of the clips measured at fewer instants ({measured} of {all}), evenly spread, within the bound on the measure's work"
        ));
    }
    let crowded = plans.iter().filter(|p| p.pairs.len() < p.all.1).count();
    if crowded > 0 {
        notes.push(format!(
            "leaf gap: {crowded} of the clips measured move more than {MAX_PAIRS} pairs of consecutive leaves; {MAX_PAIRS} of each measured, evenly spread"
        ));
    }
    let turns: HashMap<u64, &Clip> = clips
        .iter()
        .filter_map(|c| match names::turn_number(&c.name) {
            Some((n, false)) => Some((n, c)),
            _ => None,
        })
        .collect();
    let measured: Vec<(ClipGap, usize)> = plans
        .par_iter()
        .filter_map(|p| clip_gap(p, clips, &turns, leaves, nodes, reach))
        .collect();
    let instants = measured.iter().map(|m| m.1).sum();
    let clips_out: Vec<ClipGap> = measured.into_iter().map(|m| m.0).collect();
    let worst = clips_out
        .iter()
        .min_by(|a, b| a.closest.total_cmp(&b.closest))?
        .clone();
    Some(LeafGap {
        closest: worst.closest,
        clip: worst.name.clone(),
        time: worst.time,
        leaves: worst.leaves.clone(),
        paper,
        moving_clips: n,
        measured_clips: clips_out.len(),
        instants,
        clips: clips_out,
    })
}

/// One clip's closest approach, and the instants it was measured at.
fn clip_gap(
    plan: &ClipPlan,
    clips: &[Clip],
    turns: &HashMap<u64, &Clip>,
    leaves: &[Leaf],
    nodes: &Nodes,
    reach: f64,
) -> Option<(ClipGap, usize)> {
    let clip = &clips[plan.clip];
    let (movers, pairs) = (&plan.movers, &plan.pairs);
    let chains: HashSet<usize> = pairs
        .iter()
        .flat_map(|&(a, b)| [a, b])
        .flat_map(|i| nodes.chain(&leaves[i]))
        .collect();
    let start = start_pose(clip, turns, leaves, &chains);
    // What the clip does not move is placed once.
    let still: HashMap<usize, Placed<'_>> = pairs
        .iter()
        .flat_map(|&(a, b)| [a, b])
        .filter(|i| !movers.contains(i))
        .map(|i| {
            (
                i,
                Placed::new(
                    nodes.mid(&leaves[i], &start),
                    &leaves[i].faces[0].1.surface,
                    reach,
                ),
            )
        })
        .collect();
    // The side each leaf of a pair starts on of the other, fixed when first in reach.
    let mut sides = vec![[None, None]; pairs.len()];
    let mut best: Option<(f64, f64, usize)> = None;
    // Every instant sets the same channels: one pose, overwritten.
    let mut pose = start.clone();
    for &time in &plan.instants {
        pose.apply(clip, time);
        let moving: HashMap<usize, Placed<'_>> = movers
            .iter()
            .map(|&i| {
                (
                    i,
                    Placed::new(nodes.mid(&leaves[i], &pose), &leaves[i].faces[0].1.surface, reach),
                )
            })
            .collect();
        let placed = |i: usize| {
            moving
                .get(&i)
                .or_else(|| still.get(&i))
                .expect("a leaf of a pair")
        };
        for (k, &(a, b)) in pairs.iter().enumerate() {
            let (pa, pb) = (placed(a), placed(b));
            if !pa.near(pb) {
                continue;
            }
            let ab = gap(&pa.points, pb, &mut sides[k][0]);
            let ba = gap(&pb.points, pa, &mut sides[k][1]);
            if let Some(g) = [ab, ba].into_iter().flatten().min_by(f64::total_cmp)
                && best.is_none_or(|b| g < b.0)
            {
                best = Some((g, time, k));
            }
        }
    }
    let (closest, time, k) = best?;
    let (a, b) = pairs[k];
    Some((
        ClipGap {
            name: clip.name.clone(),
            closest,
            time,
            leaves: [leaves[a].name.clone(), leaves[b].name.clone()],
        },
        plan.instants.len(),
    ))
}
