//! The pass of a healthy 7R map decided by the 1-D search over an end joint
//! ([`crate::ik::redundant`]): every pair of a cube in turn, the lock value that
//! solved the cube's last reached attitude tried first; pairs the unreachability
//! certificate rejects (wrist-centre reach, axis cone) are not searched, and the
//! search itself skips lock values outside the 6R's reach ([`crate::ik::redundant::Reach`]).

use super::{ANALYTIC, Builder};
use crate::dexterity::MapError;
use crate::dexterity::driver::STAGE_CHUNK;
use crate::ik::redundant::{RedundantIk, RedundantScratch};

impl Builder<'_> {
    /// The reached bits of every cube (map order, `ceil(attitudes / 64)` words a
    /// cube). The hint is forgotten at each cube, so a cube's bits do not depend
    /// on which thread decided the cube before it.
    pub(in crate::dexterity) fn redundant_pass(&self, ik: &RedundantIk<'_>) -> Result<Vec<u64>, MapError> {
        let n_att = self.attitudes();
        let words = n_att.div_ceil(64);
        let mut bits = Vec::with_capacity(self.cells() * words);
        self.timed(ANALYTIC, |driver| {
            driver.run(
                "analytic IK (1-D search over a joint)",
                self.cells(),
                STAGE_CHUNK,
                RedundantScratch::new,
                |query, scratch, cell| {
                    scratch.forget_hint();
                    let mut cube = vec![0u64; words];
                    for a in 0..n_att {
                        let target = self.target(cell, a);
                        if self.admits(&target) && ik.reachable(&target, scratch) {
                            cube[a / 64] |= 1 << (a % 64);
                        }
                    }
                    query.tally.analytic += n_att as u64;
                    cube
                },
                |_, per_cell| {
                    for cube in per_cell {
                        bits.extend_from_slice(&cube);
                    }
                },
            )
        })?;
        Ok(bits)
    }
}
