//! The cells' `(sin φ, cos φ)` turned from their parents' ([`push_halves`])
//! against the standard library's `sin` and `cos` of the nominal angle.

use super::{Cell, FIRST_CELLS, MAX_DEPTH, push_halves, turns};
use crate::math::Real;
use std::f64::consts::PI;

/// Every cell under `cell` (nominal centre `phi`) down to `depth`, each checked.
fn check_below(cell: Cell, phi: Real, depth: u32, worst: &mut Real) {
    let err = (cell.sc.0 - phi.sin()).abs().max((cell.sc.1 - phi.cos()).abs());
    *worst = worst.max(err);
    if cell.depth == depth {
        return;
    }
    let mut stack = [cell; 2];
    push_halves(&mut stack, 0, &cell);
    assert_eq!(stack[0].half, 0.5 * cell.half);
    assert_eq!(stack[1].depth, cell.depth + 1);
    check_below(stack[0], phi - stack[0].half, depth, worst);
    check_below(stack[1], phi + stack[1].half, depth, worst);
}

#[test]
fn halved_cells_have_the_sine_and_cosine_of_their_nominal_centres() {
    let half = PI / FIRST_CELLS as Real;
    let (first, _) = turns();
    let mut worst: Real = 0.0;
    for (i, &sc) in first.iter().enumerate() {
        let cell = Cell { half, depth: 0, sc };
        // Every cell down to 10 halvings (the shipped limit) under two first
        // cells, and one path down to the stack's deepest under each.
        let depth = if i < 2 { 10 } else { 0 };
        check_below(cell, (2 * i + 1) as Real * half, depth, &mut worst);
        let (mut cell, mut phi) = (cell, (2 * i + 1) as Real * half);
        for d in 0..MAX_DEPTH {
            let mut stack = [cell; 2];
            push_halves(&mut stack, 0, &cell);
            let side = (d + i as u32) % 2;
            cell = stack[side as usize];
            phi += if side == 0 { -cell.half } else { cell.half };
            check_below(cell, phi, cell.depth, &mut worst);
        }
    }
    // Far inside the band's rounding margin (PRUNE_MARGIN = 1e-9) in every ρ.
    assert!(worst < 1e-14, "{worst}");
}
