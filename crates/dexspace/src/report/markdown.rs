//! Markdown documents: the fault-tolerance survey and the demo report.

use super::demo::{DemoSummary, FixedAttitudeTry, MapSummary, PaperNumbers, TrajectorySummary};
use crate::planner::{DEFAULT_K, DEFAULT_LAMBDA};
use crate::survey::{Survey, SurveyLock};
use std::fmt::Write as _;

/// A Markdown report of a survey: settings, the healthy arm, every case, the per-joint
/// summary and the costliest failure.
pub fn survey(survey: &Survey) -> String {
    let mut s = String::new();
    survey_settings(&mut s, survey);
    survey_cases(&mut s, survey);
    survey_joints(&mut s, survey);
    survey_costliest(&mut s, survey);
    survey_degenerate(&mut s, survey);
    s
}

/// The cases degenerate for the task, each with its warning; nothing when there are none.
fn survey_degenerate(s: &mut String, survey: &Survey) {
    if survey.degenerate_cases().next().is_none() {
        return;
    }
    let _ = writeln!(s, "\n## Degenerate locks\n");
    let _ = writeln!(
        s,
        "These locks line up axes: the task's Jacobian loses rank, so D = 0 by rank (no IK search).\n"
    );
    for c in survey.degenerate_cases() {
        let l = c.lock.as_ref().expect("single-joint cases have a lock");
        let why = c.degenerate.as_deref().unwrap_or_default();
        let _ = writeln!(s, "- {} locked at {}: warning: {why}", l.label(), l.value_text());
    }
}

fn survey_settings(s: &mut String, survey: &Survey) {
    let h = &survey.healthy;
    // l³ without float noise such as 0.008000000000000002.
    let l3 = format!("{:.9}", survey.voxel.powi(3));
    let l3 = l3.trim_end_matches('0').trim_end_matches('.');
    let _ = writeln!(s, "# Fault-tolerance survey of `{}`\n", survey.robot);
    let _ = writeln!(
        s,
        "Every joint locked in turn at {} value(s), the midpoints of {} equal bins of its limits. \
         Cube side l = {} m, {} attitudes ({}), {} Monte Carlo samples per case, seed {}.\n",
        survey.angles,
        survey.angles,
        survey.voxel,
        survey.attitude_count,
        survey.attitudes,
        survey.samples,
        survey.seed
    );
    let _ = writeln!(
        s,
        "Volume = (cubes hit by Monte Carlo samples) × l³ = cubes × {l3} m³: a cube-count estimate at \
         resolution l that counts every cube the workspace touches. Mean D is over the case's workspace \
         cubes. Kept = (cubes also in the healthy workspace) / (healthy cubes). D on shared cubes compares \
         the case with the healthy arm on the same cubes.\n"
    );
    let _ = writeln!(s, "## Healthy arm\n");
    let _ = writeln!(s, "| cubes | volume (m³) | cubes with D > 0 | mean D |");
    let _ = writeln!(s, "|---:|---:|---:|---:|");
    let _ = writeln!(
        s,
        "| {} | {:.1} | {} | {:.4} |\n",
        h.cubes, h.volume, h.reachable_cubes, h.mean_dexterity
    );
}

fn survey_cases(s: &mut String, survey: &Survey) {
    let h = &survey.healthy;
    let _ = writeln!(s, "## Single-joint failures\n");
    let _ = writeln!(
        s,
        "| joint | lock | cubes | volume (m³) | kept | mean D | Δ mean D | D on shared cubes (healthy) |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|");
    for c in &survey.cases {
        let l = c.lock.as_ref().expect("single-joint cases have a lock");
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.1} | {:.1} % | {:.4} | {:+.4} | {:.4} ({:.4}) |",
            l.label(),
            l.value_text(),
            c.cubes,
            c.volume,
            100.0 * c.workspace_kept,
            c.mean_dexterity,
            c.mean_dexterity - h.mean_dexterity,
            c.shared_mean_dexterity,
            c.healthy_shared_mean_dexterity
        );
    }
}

fn survey_joints(s: &mut String, survey: &Survey) {
    let _ = writeln!(s, "\n## Per joint, over the {} lock values\n", survey.angles);
    let _ = writeln!(
        s,
        "| joint | worst volume (m³) | mean volume (m³) | worst kept | mean kept | worst mean D (at) | mean of mean D |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|");
    for j in &survey.joints {
        let at = survey.cases[j.worst_case]
            .lock
            .as_ref()
            .map(SurveyLock::value_text)
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "| {} | {:.1} | {:.1} | {:.1} % | {:.1} % | {:.4} ({at}) | {:.4} |",
            j.label(),
            j.worst_volume,
            j.mean_volume,
            100.0 * j.worst_workspace_kept,
            100.0 * j.mean_workspace_kept,
            j.worst_mean_dexterity,
            j.mean_mean_dexterity
        );
    }
}

fn survey_costliest(s: &mut String, survey: &Survey) {
    let h = &survey.healthy;
    let c = survey.costliest_case();
    let l = c.lock.as_ref().expect("single-joint cases have a lock");
    let _ = writeln!(s, "\n## Costliest failure\n");
    let _ = writeln!(
        s,
        "{} locked at {}: mean D {:.4} against {:.4} healthy ({:+.4}), {:.1} m³ of workspace, \
         {:.1} % of the healthy workspace kept.",
        l.label(),
        l.value_text(),
        c.mean_dexterity,
        h.mean_dexterity,
        c.mean_dexterity - h.mean_dexterity,
        c.volume,
        100.0 * c.workspace_kept
    );
    let j = survey.costliest_joint();
    let _ = writeln!(
        s,
        "Over its lock values, {} costs the most on average: mean of mean D {:.4}.",
        j.label(),
        j.mean_mean_dexterity
    );
}

/// The demo's `report.md`: both experiments of the paper against its numbers, the λ
/// sweep, the joint-space trajectory and the survey.
pub fn demo(d: &DemoSummary) -> String {
    let mut r = String::new();
    let _ = writeln!(r, "# dexspace demo: the paper's experiment (§4)\n");
    let _ = writeln!(
        r,
        "Robot `paper-7r` (Table 1, modified DH, limits ±180°). Maps: cube side l = 1 m, cube centres on integer \
         coordinates, Z-Y-X Euler attitude grid Δ = 72° (125 attitudes; D has a standard error of about 0.045 at \
         D = 0.5), {} Monte Carlo samples, seed {}. IK success = position error ≤ 1e-6 m and orientation error ≤ \
         1e-6 rad, verified by FK.\n",
        d.samples, d.seed
    );
    let _ = writeln!(r, "Whole demo: {:.1} s on this machine.\n", d.seconds);
    let _ = writeln!(r, "## Joint 4 locked at 75° (Figs. 5–9)\n");
    let _ = writeln!(r, "{}.\n", map_line(&d.joint4_map));
    for (f, cap) in [
        (
            "fig5_workspace_j4_75.png",
            "Fig. 5: degraded workspace (Monte Carlo tool positions)",
        ),
        ("j4_75_dexterity_space.png", "Fig. 6: dexterity space"),
        ("j4_75_section_x0.png", "Fig. 7: section x = 0"),
        ("j4_75_section_y0.png", "Fig. 8: section y = 0"),
        ("j4_75_section_z0.png", "Fig. 9: section z = 0"),
    ] {
        let _ = writeln!(r, "![{cap}]({f})\n");
    }
    demo_planning(&mut r, d);
    demo_sweep(&mut r, d);
    demo_trajectory(&mut r, &d.trajectory);
    let _ = writeln!(
        r,
        "Interactive 3D view of the joint-6 map, both paths and the arm along the trajectory: [{0}]({0}) \
         (one self-contained page, opens from the file without a network).\n",
        d.viewer
    );
    let _ = write!(
        r,
        "\n## Beyond the paper: fault-tolerance survey of paper-7r\n\nComputed in {:.1} s \
         (files `survey.csv`, `survey.md`, `survey_dexterity.png`, `survey_volume.png`).\n\n\
         ![mean dexterity per failure](survey_dexterity.png)\n\n{}",
        d.survey.seconds,
        demote_headings(&survey(&d.survey.survey))
    );
    r
}

/// `` `robot`, locks: N workspace cubes, … `` (no final full stop).
fn map_line(m: &MapSummary) -> String {
    format!(
        "`{}`{}: {} workspace cubes, {} with D > 0, mean D {:.4}; map {} in {:.1} s ({} IK queries)",
        m.robot,
        m.locks,
        m.cubes,
        m.reachable_cubes,
        m.mean_dexterity,
        if m.reused { "reused" } else { "built" },
        m.build_seconds,
        m.ik_queries
    )
}

fn demo_planning(r: &mut String, d: &DemoSummary) {
    let pct = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:+.1} %"));
    let paper = PaperNumbers::PUBLISHED;
    let (p, i) = (&d.plain.metrics, &d.improved.metrics);
    let _ = writeln!(
        r,
        "## Joint 6 locked at 149°: fault-tolerant path planning (Figs. 10–11)\n"
    );
    let _ = writeln!(
        r,
        "{}. Start (0, 6, -3), goal (0, -3, 1) (the sign reading of docs/conventions.md §7). Improved planner: {} (optimal A*, \
         Q accumulated in the path cost).\n",
        map_line(&d.joint6_map),
        d.cost_model
    );
    let _ = writeln!(
        r,
        "| | length (m) | cubes | mean D | min D | paper length (m) | paper mean D |"
    );
    let _ = writeln!(r, "|---|---|---|---|---|---|---|");
    let _ = writeln!(
        r,
        "| plain A* | {:.3} | {} | {:.4} | {:.4} | {} | {} |",
        p.length, p.nodes, p.mean_dexterity, p.min_dexterity, paper.plain_length, paper.plain_mean_dexterity
    );
    let _ = writeln!(
        r,
        "| improved A* | {:.3} | {} | {:.4} | {:.4} | {} | {} |",
        i.length, i.nodes, i.mean_dexterity, i.min_dexterity, paper.improved_length, paper.improved_mean_dexterity
    );
    let _ = writeln!(
        r,
        "| change | {} | {} | {} | {} | +6.2 % | +56.3 % |\n",
        pct(d.length_change_pct),
        d.node_count_change,
        pct(d.mean_dexterity_change_pct),
        pct(d.min_dexterity_change_pct)
    );
    let _ = writeln!(
        r,
        "The plain length {:.3} m is the 26-connected lattice distance 5 + 4√2 of the displacement (0, 9, 4), as in \
         the paper (10.66 m). The paper's own percentages are inconsistent: it prints +84.37 % for the dexterity, \
         but (0.624 − 0.3992)/0.3992 = +56.3 %, and \"7 %\" for the length, but 11.32/10.66 − 1 = +6.2 %. We \
         therefore reproduce the relations, not the digits: the improved path is a few percent longer and has a \
         clearly higher mean and minimum dexterity. Our absolute D values differ from the paper's because its \
         maps' IK, lock conventions and sampling are not fully specified (docs/conventions.md §1, §7).\n",
        p.length
    );
    let _ = writeln!(r, "![Fig. 10: plain vs improved paths](fig10_paths.png)\n");
    let _ = writeln!(
        r,
        "![Fig. 11: dexterity along both paths](fig11_dexterity_along_paths.png)\n"
    );
    let _ = writeln!(r, "Paths (cube centres, m, and D):\n");
    for (name, plan) in [("plain", &d.plain), ("improved", &d.improved)] {
        let nodes: Vec<String> = plan
            .path
            .iter()
            .map(|q| format!("({:.0}, {:.0}, {:.0}) {:.2}", q[0], q[1], q[2], q[3]))
            .collect();
        let _ = writeln!(r, "- {name}: {}", nodes.join(" → "));
    }
}

fn demo_sweep(r: &mut String, d: &DemoSummary) {
    let _ = writeln!(r, "\n### Effect of the search coefficient λ (k = {})\n", d.k);
    let _ = writeln!(r, "| λ (voxel lengths) | length (m) | mean D | min D |");
    let _ = writeln!(r, "|---|---|---|---|");
    for row in &d.lambda_sweep {
        let l = row.lambda;
        match &row.metrics {
            Some(m) => {
                let _ = writeln!(
                    r,
                    "| {l} | {:.3} | {:.4} | {:.4} |",
                    m.length, m.mean_dexterity, m.min_dexterity
                );
            }
            None => {
                let _ = writeln!(r, "| {l} | no path | | |");
            }
        }
    }
    let _ = writeln!(
        r,
        "\nLarger λ buys dexterity with length. The defaults (λ = {DEFAULT_LAMBDA}, k = {DEFAULT_K}) are documented in \
         `dexspace::planner::DEFAULT_LAMBDA` / `DEFAULT_K`."
    );
}

fn demo_trajectory(r: &mut String, t: &TrajectorySummary) {
    let _ = writeln!(r, "\n## Beyond the paper: following the improved path in joint space\n");
    let _ = writeln!(
        r,
        "The cube path is interpolated every 1 cm and solved by IK warm-started from the previous sample (locked \
         joint held), then verified by FK. With the attitude chosen at each cube among those the map reaches there \
         (`--attitude best`):\n"
    );
    match &t.stop {
        None => {
            let _ = writeln!(
                r,
                "**followed**: {} samples over {:.3} m, largest FK error {:.1e} m / {:.1e} rad, largest joint step \
                 {:.4} rad, all joints within limits: {}.\n",
                t.samples, t.length, t.max_position_error, t.max_orientation_error, t.max_joint_jump, t.within_limits
            );
            let _ = writeln!(r, "![joint angles along the improved path](fig12_joint_angles.png)\n");
        }
        Some(stop) => {
            let _ = writeln!(
                r,
                "**cannot follow** past s = {:.3} m at ({:.2}, {:.2}, {:.2}) m: {}.\n",
                stop.s, stop.point[0], stop.point[1], stop.point[2], stop.reason
            );
        }
    }
    let _ = writeln!(
        r,
        "With one fixed attitude for the whole path: the map reaches {} of the 125 attitudes at every cube \
         of the path; {} of them can be held continuously along it (reaching an attitude at every cube centre does \
         not guarantee it between them).\n",
        t.fixed_attitudes_reached_on_every_cube, t.fixed_attitudes_followed
    );
    if !t.fixed.is_empty() {
        let _ = writeln!(r, "| attitude (alpha, beta, gamma) ° | held along the path |");
        let _ = writeln!(r, "|---|---|");
        for FixedAttitudeTry { euler, stop } in &t.fixed {
            let e = euler.map_or("?".to_string(), |(a, b, g)| {
                format!("({:.0}, {:.0}, {:.0})", a.to_degrees(), b.to_degrees(), g.to_degrees())
            });
            let held = match stop {
                None => "yes".to_string(),
                Some(stop) => format!("no: at s = {:.2} m, {}", stop.s, stop.reason),
            };
            let _ = writeln!(r, "| {e} | {held} |");
        }
    }
}

/// Shifts Markdown headings one level down so a document nests under a section.
fn demote_headings(md: &str) -> String {
    md.lines()
        .map(|l| {
            if l.starts_with('#') {
                format!("##{l}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}
