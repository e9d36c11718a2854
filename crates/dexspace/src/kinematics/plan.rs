//! [`FkPlan`]: forward kinematics compiled once per model for the LM loop.
//!
//! Each joint origin's rotation is sorted once into a kind that costs fewer flops
//! than a 3×3 product: identity (DH α = 0), a signed permutation of the columns
//! (DH α = ±90°, URDF quarter turns: no flops), a rotation about x (DH α: mixes
//! two columns) or general. Translation components that are zero are skipped.
//! The base is folded into the first origin. The frames are kept as three columns
//! and a translation on the stack and written to [`Data`] once per joint.

use super::{Data, sincos};
use crate::math::{Matrix3, Pose, Real, Rotation3, Translation3, Vector3, rodrigues};
use crate::model::{JointKind, Model};

/// An origin entry within this of 0 or ±1 counts as exactly that when the plan
/// sorts rotations and translations: `cos(π/2)` rounds to 6.1e-17 rather than 0,
/// and DH α = ±90° is meant as a quarter turn. Moving an entry by at most this
/// changes the tool pose by about `SNAP` times the arm's reach (≈1e-14 m for a
/// 10 m arm), far below the solvers' 1e-6 tolerances.
pub const SNAP: Real = 1e-15;

/// Joints whose sines and cosines are computed together before their frames (so
/// the independent evaluations overlap); longer chains go in blocks of this size.
const SINCOS_BLOCK: usize = 8;

/// How `R · O` is formed for an origin rotation `O`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Turn {
    /// `O = I`.
    Identity,
    /// `O = Rx(±90°)` (DH α = ±90°): column 1 of `R · O` is `sign` times column 2
    /// of `R`, column 2 is `−sign` times column 1.
    QuarterX { sign: Real },
    /// Column `j` of `R · O` is `sign[j]` times column `index[j]` of `R`.
    Permutation { index: [usize; 3], sign: [Real; 3] },
    /// `O = [[1, 0, 0], [0, m[0], m[1]], [0, m[2], m[3]]]` (row-major): columns 1
    /// and 2 mix.
    AboutX { m: [Real; 4] },
    /// Any other rotation.
    General(Matrix3<Real>),
}

/// A constant transform `O` applied as `frame · O`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fixed {
    turn: Turn,
    /// The translation of `O` (m); components snapped to 0 are skipped.
    translation: [Real; 3],
    nonzero: [bool; 3],
}

/// What a joint's motion does to the frame.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Motion {
    /// Revolute about +z: columns 0 and 1 mix.
    RevoluteZ,
    /// Revolute about a general unit axis.
    Revolute(Vector3<Real>),
    /// Prismatic along a unit axis.
    Prismatic(Vector3<Real>),
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Link {
    /// The joint origin (identity for the first joint: the base takes it).
    origin: Fixed,
    motion: Motion,
    offset: Real,
}

/// Forward kinematics of one model in the cheapest form for its geometry; build
/// once with [`FkPlan::new`] and evaluate with [`FkPlan::forward`]. Agrees with
/// [`super::forward_kinematics`] to a few ulp plus the [`SNAP`] of near-zero entries.
#[derive(Debug, Clone, PartialEq)]
pub struct FkPlan {
    /// `base · origin_0` (`world_from_joint_0` before joint 0's motion).
    start: Pose,
    links: Vec<Link>,
    tool: Fixed,
}

/// The frame being built: the columns of its rotation and its translation.
#[derive(Clone, Copy)]
struct Frame {
    c: [Vector3<Real>; 3],
    t: Vector3<Real>,
}

impl Frame {
    fn from_pose(p: &Pose) -> Frame {
        let m = p.rotation.matrix();
        Frame {
            c: [
                m.column(0).into_owned(),
                m.column(1).into_owned(),
                m.column(2).into_owned(),
            ],
            t: p.translation.vector,
        }
    }

    #[inline(always)]
    fn pose(&self) -> Pose {
        let r = Matrix3::from_columns(&self.c);
        Pose::from_parts(Translation3::from(self.t), Rotation3::from_matrix_unchecked(r))
    }

    /// `self · O`.
    #[inline(always)]
    fn apply(&mut self, o: &Fixed) {
        for k in 0..3 {
            if o.nonzero[k] {
                self.t += self.c[k] * o.translation[k];
            }
        }
        match o.turn {
            Turn::Identity => {}
            Turn::QuarterX { sign } => {
                let c1 = self.c[1];
                self.c[1] = self.c[2] * sign;
                self.c[2] = c1 * -sign;
            }
            Turn::Permutation { index, sign } => {
                let c = self.c;
                self.c = [c[index[0]] * sign[0], c[index[1]] * sign[1], c[index[2]] * sign[2]];
            }
            Turn::AboutX { m } => {
                let (c1, c2) = (self.c[1], self.c[2]);
                self.c[1] = c1 * m[0] + c2 * m[2];
                self.c[2] = c1 * m[1] + c2 * m[3];
            }
            Turn::General(m) => self.rotate(&m),
        }
    }

    /// `R ← R · m`.
    #[inline(always)]
    fn rotate(&mut self, m: &Matrix3<Real>) {
        let c = self.c;
        self.c = std::array::from_fn(|j| c[0] * m[(0, j)] + c[1] * m[(1, j)] + c[2] * m[(2, j)]);
    }

    /// The joint's motion with `(sin v, cos v)` of its value `v` (rad or m).
    #[inline(always)]
    fn advance(&mut self, motion: &Motion, v: Real, (s, c): (Real, Real)) {
        match motion {
            Motion::RevoluteZ => {
                let (c0, c1) = (self.c[0], self.c[1]);
                self.c[0] = c0 * c + c1 * s;
                self.c[1] = c1 * c - c0 * s;
            }
            Motion::Revolute(axis) => {
                self.rotate(&rodrigues(axis, s, c));
            }
            Motion::Prismatic(axis) => {
                self.t += self.c[0] * (axis.x * v) + self.c[1] * (axis.y * v) + self.c[2] * (axis.z * v);
            }
        }
    }
}

/// `v` with entries within [`SNAP`] of 0 or ±1 set to that value.
fn snapped(v: Real) -> Real {
    for target in [0.0, 1.0, -1.0] {
        if (v - target).abs() <= SNAP {
            return target;
        }
    }
    v
}

/// The kind of rotation `m` is.
fn turn_of(m: &Matrix3<Real>) -> Turn {
    let s = m.map(snapped);
    let mut index = [0; 3];
    let mut sign = [0.0; 3];
    let mut used = [false; 3];
    let is_permutation = (0..3).all(|j| {
        let col = s.column(j);
        let Some(i) = (0..3).find(|&i| col[i] != 0.0) else {
            return false;
        };
        let ok = col[i].abs() == 1.0 && (0..3).all(|k| k == i || col[k] == 0.0) && !used[i];
        used[i] = true;
        index[j] = i;
        sign[j] = col[i];
        ok
    });
    if is_permutation {
        if index == [0, 1, 2] && sign == [1.0; 3] {
            return Turn::Identity;
        }
        if index == [0, 2, 1] && sign[0] == 1.0 && sign[2] == -sign[1] {
            return Turn::QuarterX { sign: sign[1] };
        }
        return Turn::Permutation { index, sign };
    }
    let about_x = m[(0, 0)] == 1.0 && [m[(0, 1)], m[(0, 2)], m[(1, 0)], m[(2, 0)]].iter().all(|v| *v == 0.0);
    if about_x {
        return Turn::AboutX {
            m: [m[(1, 1)], m[(1, 2)], m[(2, 1)], m[(2, 2)]],
        };
    }
    Turn::General(*m)
}

fn fixed_of(p: &Pose) -> Fixed {
    let t = p.translation.vector.map(snapped);
    Fixed {
        turn: turn_of(p.rotation.matrix()),
        translation: [t.x, t.y, t.z],
        nonzero: [t.x != 0.0, t.y != 0.0, t.z != 0.0],
    }
}

impl FkPlan {
    /// The plan of `model`'s chain, base and tool.
    pub fn new(model: &Model) -> FkPlan {
        let joints = model.joints();
        let start = match joints.first() {
            Some(j) => model.base() * j.origin,
            None => *model.base(),
        };
        let links = joints
            .iter()
            .enumerate()
            .map(|(i, j)| Link {
                origin: if i == 0 {
                    fixed_of(&Pose::identity())
                } else {
                    fixed_of(&j.origin)
                },
                motion: match j.kind {
                    JointKind::Revolute if j.axis.into_inner() == Vector3::z() => Motion::RevoluteZ,
                    JointKind::Revolute => Motion::Revolute(j.axis.into_inner()),
                    JointKind::Prismatic => Motion::Prismatic(j.axis.into_inner()),
                },
                offset: j.offset,
            })
            .collect();
        FkPlan {
            start,
            links,
            tool: fixed_of(model.tool()),
        }
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// Forward kinematics at `q` (rad / m): fills `data.joint_frames` and
    /// `data.tool` as [`super::forward_kinematics`] does and returns `world_from_tool`.
    ///
    /// # Panics
    /// If `q` or `data` do not have [`FkPlan::dof`] joints.
    pub fn forward(&self, data: &mut Data, q: &[Real]) -> Pose {
        assert_eq!(q.len(), self.links.len(), "joint vector length");
        assert_eq!(data.joint_frames.len(), self.links.len(), "kinematics data size");
        let mut frame = Frame::from_pose(&self.start);
        let blocks = self.links.chunks(SINCOS_BLOCK).zip(q.chunks(SINCOS_BLOCK));
        for ((links, qs), slots) in blocks.zip(data.joint_frames.chunks_mut(SINCOS_BLOCK)) {
            let mut sc = [(0.0, 1.0); SINCOS_BLOCK];
            for ((slot, link), &qi) in sc.iter_mut().zip(links).zip(qs) {
                *slot = sincos::sin_cos(qi + link.offset);
            }
            for (((link, &qi), slot), &s) in links.iter().zip(qs).zip(slots).zip(&sc) {
                frame.apply(&link.origin);
                frame.advance(&link.motion, qi + link.offset, s);
                *slot = frame.pose();
            }
        }
        frame.apply(&self.tool);
        data.tool = frame.pose();
        data.tool
    }

    /// [`super::jacobian_from_frames`] (the same values) from the frames and tool
    /// pose left in `data` by [`FkPlan::forward`], without reading the model's joints.
    pub fn jacobian(&self, data: &mut Data) {
        let p_tool = data.tool.translation.vector;
        let columns = data.jacobian.as_mut_slice().chunks_exact_mut(6);
        for ((link, frame), col) in self.links.iter().zip(&data.joint_frames).zip(columns) {
            let values = match link.motion {
                Motion::RevoluteZ => {
                    let a = frame.rotation.matrix().column(2).into_owned();
                    let lin = a.cross(&(p_tool - frame.translation.vector));
                    [lin.x, lin.y, lin.z, a.x, a.y, a.z]
                }
                Motion::Revolute(axis) => {
                    let a = frame.rotation * axis;
                    let lin = a.cross(&(p_tool - frame.translation.vector));
                    [lin.x, lin.y, lin.z, a.x, a.y, a.z]
                }
                Motion::Prismatic(axis) => {
                    let a = frame.rotation * axis;
                    [a.x, a.y, a.z, 0.0, 0.0, 0.0]
                }
            };
            col.copy_from_slice(&values);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{rot_x, rot_y, rot_z};

    #[test]
    fn rotations_are_sorted_by_kind() {
        assert_eq!(turn_of(rot_x(0.0).matrix()), Turn::Identity);
        // R·Rx(±90°): column 1 becomes ±column 2, column 2 becomes ∓column 1.
        let quarter = std::f64::consts::FRAC_PI_2;
        assert_eq!(turn_of(rot_x(quarter).matrix()), Turn::QuarterX { sign: 1.0 });
        assert_eq!(turn_of(rot_x(-quarter).matrix()), Turn::QuarterX { sign: -1.0 });
        // Rz(90°): column 0 becomes column 1, column 1 becomes −column 0.
        assert_eq!(
            turn_of(rot_z(quarter).matrix()),
            Turn::Permutation {
                index: [1, 0, 2],
                sign: [1.0, -1.0, 1.0]
            }
        );
        let a = rot_x(0.3);
        let m = a.matrix();
        assert_eq!(
            turn_of(m),
            Turn::AboutX {
                m: [m[(1, 1)], m[(1, 2)], m[(2, 1)], m[(2, 2)]]
            }
        );
        let g = rot_z(0.2) * rot_y(0.1);
        assert_eq!(turn_of(g.matrix()), Turn::General(*g.matrix()));
        // A reflection-free matrix with a zero column is not a permutation.
        assert!(matches!(turn_of(&Matrix3::zeros()), Turn::General(_)));
    }
}
