//! The tolerant stage: per cube of the pre-failure map, every reached attitude
//! scanned for every joint's locks over its range (`forall`), the surviving
//! attitudes kept, and the cube's worst failure (module docs of `tolerant`).

use super::checkpoint::{BLOCK_CUBES, CubeBlocks};
use super::{Scanned, TolerantError, WorstFailure};
use crate::attitude::Task;
use crate::dexterity::{DexterityMap, MapError, Progress};
use crate::ik::TaskMask;
use crate::ik::lock_range::{LockFamily, LockScanner, LockTarget, ScanScratch};
use crate::math::{Pose, Real, Rotation3, Translation3, Vector3};
use rayon::prelude::*;
use std::ops::Range;

/// No witness: the joint's scan reached the attitude at every sample.
const NONE: u16 = u16::MAX;

/// The tolerant bitsets and worst failures of every cube of `pre`, in cell order,
/// and, when `soft`, the sum over cubes of their soft scores ([`Stage::cube`]; 0
/// otherwise). `degenerate[p]`: the coarse sample of joint `p` whose lock the rank
/// decides.
pub(super) fn scan_all(
    pre: &DexterityMap,
    families: &[LockFamily],
    degenerate: &[Option<usize>],
    task: Task,
    soft: bool,
    progress: &dyn Progress,
    blocks: Option<&CubeBlocks<'_>>,
) -> Result<(Scanned, Real), TolerantError> {
    let mask = match task {
        Task::Pose => TaskMask::Full,
        Task::Axis => TaskMask::Axis,
        Task::Position => TaskMask::Position,
    };
    let scanners = families
        .iter()
        .map(|f| f.scanner(mask))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| {
            TolerantError::Map(MapError::Settings {
                field: "range",
                message: e.to_string(),
            })
        })?;
    let stage = Stage {
        pre,
        scanners: &scanners,
        degenerate,
        task,
        soft,
    };
    progress.start("tolerant", pre.len() as u64);
    let scanned = stage.blocks(progress, blocks);
    progress.finish();
    scanned
}

impl<'f> Stage<'_, 'f> {
    /// Every cube, in blocks taken from and saved to `blocks` when there is a
    /// checkpoint (a block loaded from it adds no soft score: the soft build keeps none).
    fn blocks(
        &self,
        progress: &dyn Progress,
        blocks: Option<&CubeBlocks<'_>>,
    ) -> Result<(Scanned, Real), TolerantError> {
        let cubes = self.pre.len();
        let size = blocks.map_or(cubes.max(1), |_| BLOCK_CUBES);
        let (mut bits, mut worst) = (Vec::with_capacity(cubes), Vec::with_capacity(cubes));
        let mut soft = 0.0;
        for (n, first) in (0..cubes).step_by(size).enumerate() {
            let range = first..(first + size).min(cubes);
            let part = match blocks.and_then(|b| b.load(n, &range)) {
                Some(part) => {
                    progress.advance(range.len() as u64);
                    part
                }
                None => {
                    let (part, score) = self.range(range, progress)?;
                    soft += score;
                    if let Some(b) = blocks {
                        b.save(n, first, &part)?;
                    }
                    part
                }
            };
            bits.extend(part.0);
            worst.extend(part.1);
        }
        Ok(((bits, worst), soft))
    }

    /// The cubes of `range`, in parallel, and the sum of their soft scores.
    fn range(&self, range: Range<usize>, progress: &dyn Progress) -> Result<(Scanned, Real), MapError> {
        type Cube = (Vec<u64>, Option<WorstFailure>, Real);
        let results: Vec<Option<Cube>> = range
            .into_par_iter()
            .map_init(
                || self.scanners.iter().map(LockScanner::scratch).collect::<Vec<_>>(),
                |scratch, n| {
                    if progress.cancelled() {
                        return None;
                    }
                    let r = self.cube(n, scratch);
                    progress.advance(1);
                    Some(r)
                },
            )
            .collect();
        let results: Option<Vec<_>> = results.into_iter().collect();
        let results = results.ok_or(MapError::Cancelled)?;
        // Summed in cell order, so the score does not depend on the thread count.
        let soft = results.iter().map(|r| r.2).sum();
        Ok((results.into_iter().map(|(b, w, _)| (b, w)).unzip(), soft))
    }
}

struct Stage<'a, 'f> {
    pre: &'a DexterityMap,
    scanners: &'a [LockScanner<'f>],
    degenerate: &'a [Option<usize>],
    task: Task,
    /// Also score each cube softly (every sample of every joint evaluated).
    soft: bool,
}

impl<'f> Stage<'_, 'f> {
    fn target(&self, centre: &Vector3<Real>, rotation: &Rotation3<Real>) -> LockTarget {
        match self.task {
            Task::Position => LockTarget::Position(*centre),
            Task::Pose | Task::Axis => LockTarget::Pose(Pose::from_parts(Translation3::from(*centre), *rotation)),
        }
    }

    /// One cube: its tolerant bits, worst failure and soft score. The soft score (0
    /// unless `soft`) is the best, over the cube's pre-failure attitudes, of the
    /// product over joints of the share of the joint's lock samples that keep the
    /// attitude ([`LockScanner::coverage`]; a degenerate sample keeps none): 1 for a
    /// cube with a tolerant attitude, and short of it by how much of the ranges fail.
    fn cube(&self, n: usize, scratch: &mut [ScanScratch<'f>]) -> (Vec<u64>, Option<WorstFailure>, Real) {
        let bits = self.pre.cell_bits(n);
        let centre = self.pre.centre(self.pre.cells()[n].key);
        let rotations = self.pre.attitudes().rotations();
        let reached: Vec<usize> = (0..rotations.len())
            .filter(|&a| bits[a / 64] >> (a % 64) & 1 == 1)
            .collect();
        let joints = self.scanners.len();
        let number = |p: usize| self.scanners[p].family().range().0;
        // A degenerate lock removes every attitude: each is lost, and no joint numbered
        // above the first degenerate one can be the worst failure (it removes no more,
        // and a tie goes to the lower joint), so those joints need no scan.
        let first_degenerate = (0..joints).filter(|&p| self.degenerate[p].is_some()).map(number).min();
        let needed = |p: usize| self.degenerate[p].is_some() || first_degenerate.is_none_or(|d| number(p) < d);
        let mut keep = bits.to_vec();
        // witness[p][i]: the sample at which joint p's scan lost attitude reached[i].
        let mut witness = vec![vec![NONE; reached.len()]; joints];
        let mut soft: Real = 0.0;
        for (i, &a) in reached.iter().enumerate() {
            let target = self.target(&centre, &rotations[a]);
            let mut lost = false;
            let mut share = 1.0;
            for p in (0..joints).filter(|&p| self.soft || needed(p)) {
                let k = if self.soft {
                    let c = self.scanners[p].coverage(&target, self.degenerate[p], &mut scratch[p]);
                    share *= c.fraction();
                    // A degenerate sample is the witness, as without the soft score.
                    self.degenerate[p].or(c.witness).filter(|_| needed(p))
                } else {
                    match self.degenerate[p] {
                        Some(k) => Some(k),
                        None => self.scanners[p].forall_sample(&target, &mut scratch[p]).err(),
                    }
                };
                if let Some(k) = k {
                    witness[p][i] = k as u16;
                    lost = true;
                }
            }
            if lost {
                keep[a / 64] &= !(1u64 << (a % 64));
            }
            soft = soft.max(share);
        }
        let worst = self.worst(&centre, &reached, &witness, scratch);
        (keep, worst, if self.soft { soft } else { 0.0 })
    }

    /// The worst failure among each joint's most frequent witness (module docs).
    fn worst(
        &self,
        centre: &Vector3<Real>,
        reached: &[usize],
        witness: &[Vec<u16>],
        scratch: &mut [ScanScratch<'f>],
    ) -> Option<WorstFailure> {
        let rotations = self.pre.attitudes().rotations();
        let removed: Vec<u32> = witness
            .iter()
            .map(|w| w.iter().filter(|&&k| k != NONE).count() as u32)
            .collect();
        let mut order: Vec<usize> = (0..witness.len()).collect();
        order.sort_by_key(|&p| (std::cmp::Reverse(removed[p]), p));
        let mut best: Option<(usize, usize, u32)> = None;
        for p in order {
            // `order` is by count, then joint: a later joint removing no more than the
            // best count cannot beat it (a tie goes to the lower joint).
            if removed[p] == 0 || best.is_some_and(|(_, _, c)| removed[p] <= c) {
                break;
            }
            let k = most_frequent(&witness[p], self.scanners[p].family().values().len());
            let count = if self.degenerate[p] == Some(k) {
                reached.len() as u32
            } else {
                let mut count = 0;
                for (i, &a) in reached.iter().enumerate() {
                    let lost = witness[p][i] == k as u16
                        || !self.scanners[p].sample_reached(k, &self.target(centre, &rotations[a]), &mut scratch[p]);
                    count += u32::from(lost);
                }
                count
            };
            let number = |p: usize| self.scanners[p].family().range().0;
            if best.is_none_or(|(q, _, c)| count > c || (count == c && number(p) < number(q))) {
                best = Some((p, k, count));
            }
        }
        best.map(|(p, k, removed)| WorstFailure {
            joint: self.scanners[p].family().range().0 + 1,
            value: self.scanners[p].family().values()[k],
            removed,
        })
    }
}

/// The sample most often a witness (ties: the lower sample, the smaller value).
fn most_frequent(witness: &[u16], samples: usize) -> usize {
    let mut counts = vec![0u32; samples];
    for &k in witness.iter().filter(|&&k| k != NONE) {
        counts[k as usize] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(0);
    counts.iter().position(|&c| c == top).unwrap_or(0)
}
