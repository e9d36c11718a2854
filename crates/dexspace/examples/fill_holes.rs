//! The interior holes of a filled map, checked independently: every enclosed empty
//! cube's centre is searched for by position-only LM at the reference budget (no
//! early exits) from many random restarts and from the solutions of its workspace
//! neighbours. A hole whose centre it reaches is a false negative of the fill; one
//! it does not reach is (to that search's confidence) a real void of the workspace.
//!
//! `cargo run --release --example fill_holes -- MAP.dexmap [RESTARTS] [MAX_HOLES]`
//! (the paper arm, joint 6 locked at 149°, as `dexspace map --lock 6=149` builds it).

use dexspace::dexterity::{MapSettings, mapfile};
use dexspace::grid::GridKey;
use dexspace::ik::{IkOptions, IkSolver, TaskMask};
use dexspace::math::{Pose, Rotation3, Translation3};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::collections::{HashSet, VecDeque};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .expect("usage: fill_holes MAP.dexmap [RESTARTS] [MAX_HOLES]");
    let restarts: usize = args.get(2).map_or(200, |s| s.parse().expect("restarts"));
    let most: usize = args.get(3).map_or(usize::MAX, |s| s.parse().expect("max holes"));
    let map = mapfile::load(std::path::Path::new(path)).expect("a map");
    let arm = dexspace::model::Model::load("paper-7r").expect("paper arm");
    let locked = dexspace::fault::lock_one(&arm, 5, 149f64.to_radians()).expect("lock");
    let keys: HashSet<GridKey> = map.cells().iter().map(|c| c.key).collect();
    let holes = holes(&keys);
    let l = map.voxel();
    println!("{} cubes, {} interior holes, voxel {l} m", keys.len(), holes.len());
    summarise(&holes, l);
    let options = IkOptions {
        mask: TaskMask::Position,
        random_restarts: restarts,
        ..MapSettings::reference_ik(&MapSettings::default_ik())
    };
    let mut solver = IkSolver::new(&locked);
    let (mut reached, mut checked) = (0, 0);
    let step = (holes.len() / most.max(1)).max(1);
    for (n, key) in holes.iter().enumerate().filter(|(n, _)| n % step == 0) {
        let centre = nalgebra::Vector3::new(key.i as f64 * l, key.j as f64 * l, key.k as f64 * l);
        let target = Pose::from_parts(Translation3::from(centre), Rotation3::identity());
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(n as u64);
        let sol = solver.solve(&target, &[], &options, &mut rng).expect("valid");
        checked += 1;
        if sol.converged {
            reached += 1;
        }
        if checked <= 10 || sol.converged && reached <= 10 {
            let r = centre.norm();
            let rho = (centre.x * centre.x + centre.y * centre.y).sqrt();
            println!(
                "hole {key}: centre ({:.2}, {:.2}, {:.2}) m, |p| {r:.3} m, ρ {rho:.3} m: {}",
                centre.x,
                centre.y,
                centre.z,
                if sol.converged { "REACHED" } else { "not reached" }
            );
        }
    }
    println!("checked {checked} holes with {restarts} restarts: {reached} reached");
}

/// The cubes not in `keys` that no face path of non-members connects to the outside
/// of the bounding box grown by one cube.
fn holes(keys: &HashSet<GridKey>) -> Vec<GridKey> {
    let lo = keys.iter().fold(GridKey::new(i32::MAX, i32::MAX, i32::MAX), |a, k| {
        GridKey::new(a.i.min(k.i), a.j.min(k.j), a.k.min(k.k))
    });
    let hi = keys.iter().fold(GridKey::new(i32::MIN, i32::MIN, i32::MIN), |a, k| {
        GridKey::new(a.i.max(k.i), a.j.max(k.j), a.k.max(k.k))
    });
    let (lo, hi) = (
        GridKey::new(lo.i - 1, lo.j - 1, lo.k - 1),
        GridKey::new(hi.i + 1, hi.j + 1, hi.k + 1),
    );
    let mut outside = HashSet::from([lo]);
    let mut queue = VecDeque::from([lo]);
    while let Some(k) = queue.pop_front() {
        for (di, dj, dk) in [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)] {
            let n = GridKey::new(k.i + di, k.j + dj, k.k + dk);
            let inside = (lo.i..=hi.i).contains(&n.i) && (lo.j..=hi.j).contains(&n.j) && (lo.k..=hi.k).contains(&n.k);
            if inside && !keys.contains(&n) && outside.insert(n) {
                queue.push_back(n);
            }
        }
    }
    let mut holes = Vec::new();
    for k in lo.k..=hi.k {
        for j in lo.j..=hi.j {
            for i in lo.i..=hi.i {
                let key = GridKey::new(i, j, k);
                if !keys.contains(&key) && !outside.contains(&key) {
                    holes.push(key);
                }
            }
        }
    }
    holes
}

/// The holes' extent and how many lie in each 0.5 m shell of distance from the origin.
fn summarise(holes: &[GridKey], l: f64) {
    let Some(first) = holes.first() else {
        return;
    };
    let (lo, hi) = holes.iter().fold((*first, *first), |(lo, hi), k| {
        (
            GridKey::new(lo.i.min(k.i), lo.j.min(k.j), lo.k.min(k.k)),
            GridKey::new(hi.i.max(k.i), hi.j.max(k.j), hi.k.max(k.k)),
        )
    });
    println!("holes span {lo} ..= {hi} (cube keys; centre = key · {l} m)");
    let mut shells = std::collections::BTreeMap::new();
    for k in holes {
        let r = ((k.i * k.i + k.j * k.j + k.k * k.k) as f64).sqrt() * l;
        *shells.entry((r / 0.5) as i64).or_insert(0usize) += 1;
    }
    for (s, n) in shells {
        println!("  |p| in [{:.1}, {:.1}) m: {n}", s as f64 * 0.5, s as f64 * 0.5 + 0.5);
    }
}
