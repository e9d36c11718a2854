//! Robot collision geometry (issue 24 items 2, 3 and 5): robots/ur5-collision.toml
//! with distances computed by hand from UR's DH table, TOML `[[links]]` errors, URDF
//! `<collision>` primitives and meshes (STL, OBJ), package paths, and the
//! allowed-collision matrix's adjacency.
use crate::common;

use common::{temp_dir, write_file};
use dexspace::collision::{
    CollisionError, CollisionMatrix, PackageResolver, PairRule, RobotGeometry, Scratch, load_geometry, self_clearance,
    self_collision,
};
use dexspace::math::Real;
use dexspace::model::Model;
use std::path::Path;

const EPS: Real = 1e-12;
/// UR5 DH lengths (m), robots/SOURCES.md.
const A2: Real = 0.425;
const A3: Real = 0.39225;
const D4: Real = 0.10915;
const D5: Real = 0.09465;
/// The capsule radii of robots/ur5-collision.toml (m): base column, forearm, wrist.
const R_BASE: Real = 0.075;
const R_FOREARM: Real = 0.05;
const R_WRIST: Real = 0.045;

fn ur5() -> (Model, RobotGeometry) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/ur5-collision.toml");
    let robot = path.to_str().unwrap();
    let model = Model::load(robot).unwrap();
    let geometry = load_geometry(robot, &model, &PackageResolver::new())
        .unwrap()
        .expect("geometry");
    (model, geometry)
}

fn link(g: &RobotGeometry, name: &str) -> usize {
    g.links()
        .iter()
        .position(|l| l.name() == name)
        .unwrap_or_else(|| panic!("no link {name}"))
}

fn placed(g: &RobotGeometry, m: &Model, degrees: &[Real]) -> Scratch {
    let q: Vec<Real> = degrees.iter().map(|d| d.to_radians()).collect();
    let mut scratch = Scratch::new(g);
    scratch.place(g, m, &q);
    scratch
}

#[test]
fn ur5_forearm_and_flange_are_apart_by_the_hand_computed_distance_at_zero() {
    let (m, g) = ur5();
    assert_eq!(g.links().len(), 6);
    let sc = placed(&g, &m, &[0.0; 6]);
    // At q = 0 the forearm runs along x at y = 0, z = d1, ending at the wrist
    // x = -(a2 + a3); link 6 runs along -y at that x, from y = -d4, at z = d1 - d5.
    // Nearest points: the forearm's end and link 6's start, d4 across and d5 down.
    let want = D4.hypot(D5) - R_FOREARM - R_WRIST;
    let got = sc.link_gap(&g, link(&g, "link3"), link(&g, "link6"));
    assert!((got - want).abs() < EPS, "{got} against {want}");
    assert!(got > 0.0);
    let acm = CollisionMatrix::adjacent_only(&g);
    assert_eq!(self_collision(&g, &acm, &sc), None);
}

#[test]
fn ur5_folded_elbow_puts_the_wrist_into_the_base_column() {
    let (m, g) = ur5();
    let sc = placed(&g, &m, &[0.0, 0.0, 180.0, 0.0, 0.0, 0.0]);
    // Elbow folded back: the wrist lands at x = -(a2 - a3), z = d1, beside the top of
    // the base column (the z axis from 0 to d1); link 4 leaves it along -y.
    let want = (A2 - A3) - R_BASE - R_WRIST;
    let got = sc.link_gap(&g, link(&g, "link1"), link(&g, "link4"));
    assert!((got - want).abs() < EPS, "{got} against {want}");
    assert!(got < 0.0);
    let acm = CollisionMatrix::adjacent_only(&g);
    assert!(self_collision(&g, &acm, &sc).is_some());
    let (clearance, pair) = self_clearance(&g, &acm, &sc);
    assert!(clearance <= want + EPS && pair.is_some());
    // And the same from the file's named configuration.
    let folded = m.configuration("folded").unwrap().to_vec();
    let mut sc2 = Scratch::new(&g);
    sc2.place(&g, &m, &folded);
    assert!((sc2.link_gap(&g, link(&g, "link1"), link(&g, "link4")) - want).abs() < EPS);
}

#[test]
fn ur5_matrix_disables_adjacent_pairs_and_is_deterministic() {
    let (_, g) = ur5();
    let a = CollisionMatrix::build(&g, 200, 7, &[]);
    let b = CollisionMatrix::build(&g, 200, 7, &[]);
    assert_eq!(a.pairs, b.pairs);
    assert_eq!(a.pairs.len(), 15);
    let rule = |x: &str, y: &str| {
        let (i, j) = (link(&g, x), link(&g, y));
        a.pairs
            .iter()
            .find(|p| p.a == i.min(j) && p.b == i.max(j))
            .unwrap()
            .rule
    };
    assert_eq!(rule("link1", "link2"), PairRule::Adjacent);
    assert_eq!(rule("link5", "link6"), PairRule::Adjacent);
    // The SRDF names a pair: disabled by it unless an earlier rule took it.
    let srdf = CollisionMatrix::build(
        &g,
        0,
        7,
        &[("link6".into(), "link1".into()), ("link2".into(), "link1".into())],
    );
    let r = |x: &str, y: &str| {
        let (i, j) = (link(&g, x), link(&g, y));
        srdf.pairs
            .iter()
            .find(|p| p.a == i.min(j) && p.b == i.max(j))
            .unwrap()
            .rule
    };
    assert_eq!(r("link1", "link6"), PairRule::Srdf);
    assert_eq!(r("link1", "link2"), PairRule::Adjacent);
}

fn geometry_error(dir: &Path, name: &str, text: &str) -> String {
    let path = write_file(dir, name, text);
    let model = Model::load(&path).unwrap();
    match load_geometry(&path, &model, &PackageResolver::new()) {
        Err(e) => e.to_string(),
        Ok(g) => panic!("expected an error, got {:?}", g.map(|g| g.links().len())),
    }
}

const DH2: &str = "name = \"two\"\nconvention = \"modified-dh\"\n[[joints]]\na = 0\nalpha = 0\nd = 0.3\ntheta = 0\n[[joints]]\na = 0.5\nalpha = 0\nd = 0\ntheta = 0\n";

#[test]
fn toml_links_refuse_bad_radii_and_extra_entries() {
    let dir = temp_dir();
    let msg = geometry_error(
        dir.path(),
        "neg.toml",
        &format!("{DH2}[[links]]\nradius = 0.1\n[[links]]\nradius = -0.2\n"),
    );
    assert!(
        msg.contains("links[2].radius") && msg.contains("-0.2 must be positive"),
        "{msg}"
    );
    let msg = geometry_error(dir.path(), "nan.toml", &format!("{DH2}[[links]]\nradius = nan\n"));
    assert!(msg.contains("links[1].radius") && msg.contains("NaN"), "{msg}");
    let extra = format!("{DH2}[[links]]\nradius = 0.1\n[[links]]\nradius = 0.1\n[[links]]\nradius = 0.1\n");
    let msg = geometry_error(dir.path(), "extra.toml", &extra);
    assert!(msg.contains("3 [[links]] entries for 2 joints"), "{msg}");
    let tool = format!("{DH2}[tool_shape]\nkind = \"cone\"\nradius = 0.1\n");
    let msg = geometry_error(dir.path(), "tool.toml", &tool);
    assert!(
        msg.contains("tool_shape.kind") && msg.contains("unknown kind `cone`"),
        "{msg}"
    );
}

#[test]
fn toml_links_follow_modified_dh_segments() {
    let dir = temp_dir();
    // Link 1 (frame 1) carries row 2's a = 0.5 along its x; a tool sphere sits 0.1 m
    // beyond the flange. At q = 0 both lie along x: the capsule ends at x = 0.5 and the
    // sphere is centred at x = 0.6; with q2 = 0 its frame is link 1's, so they touch.
    let text = format!(
        "{DH2}[[links]]\nradius = 0.05\n[[links]]\nradius = 0.05\n[tool_shape]\nkind = \"sphere\"\nradius = 0.02\nxyz = [0.1, 0, 0]\n"
    );
    let path = write_file(dir.path(), "two.toml", &text);
    let model = Model::load(&path).unwrap();
    let g = load_geometry(&path, &model, &PackageResolver::new()).unwrap().unwrap();
    let names: Vec<&str> = g.links().iter().map(|l| l.name()).collect();
    assert_eq!(names, ["link0", "link1", "tool"]);
    // link0 → link1 → link2 (no geometry) → tool: the tool is adjacent to link1.
    assert_eq!(g.adjacent(), &[(0, 1), (1, 2)]);
    let mut sc = Scratch::new(&g);
    sc.place(&g, &model, &[0.0, 0.0]);
    // The column (row 1, d = 0.3 along z of the base) and the tool sphere at
    // (0.6, 0, 0.3): 0.6 apart less both radii.
    assert!((sc.link_gap(&g, 0, 2) - (0.6 - 0.05 - 0.02)).abs() < EPS);
}

/// A binary STL of the unit tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1).
fn tetra_stl() -> Vec<u8> {
    let v: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mut out = vec![0u8; 80];
    out.extend((faces.len() as u32).to_le_bytes());
    for f in faces {
        out.extend([0f32; 3].iter().flat_map(|x| x.to_le_bytes()));
        for i in f {
            out.extend(v[i].iter().flat_map(|x| x.to_le_bytes()));
        }
        out.extend([0u8, 0u8]);
    }
    out
}

const URDF_HEAD: &str = r#"<robot name="r"><link name="base"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="1"/></joint>"#;

fn urdf_with(l1_geometry: &str) -> String {
    format!(
        r#"{URDF_HEAD}<link name="l1"><collision><origin xyz="0 0 0.5"/><geometry>{l1_geometry}</geometry></collision></link></robot>"#
    )
}

fn load(dir: &Path, text: &str, packages: &[(&str, &Path)]) -> Result<(Model, Option<RobotGeometry>), CollisionError> {
    let path = write_file(dir, "r.urdf", text);
    let model = Model::load(&path).unwrap();
    let mut resolver = PackageResolver::new();
    for (n, d) in packages {
        resolver.add(n, d);
    }
    load_geometry(&path, &model, &resolver).map(|g| (model, g))
}

#[test]
fn urdf_primitives_and_meshes_are_read_with_scale_and_packages() {
    let dir = temp_dir();
    for geom in [
        r#"<sphere radius="0.1"/>"#,
        r#"<cylinder radius="0.1" length="0.4"/>"#,
        r#"<capsule radius="0.1" length="0.4"/>"#,
    ] {
        let (_, g) = load(dir.path(), &urdf_with(geom), &[]).unwrap();
        assert_eq!(g.unwrap().links().len(), 2, "{geom}");
    }
    let pkg = dir.path().join("my_robot");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    std::fs::write(pkg.join("meshes/tetra.stl"), tetra_stl()).unwrap();
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::fs::write(pkg.join("meshes/tetra.obj"), obj).unwrap();
    for (file, packages) in [
        ("package://my_robot/meshes/tetra.stl", vec![]),
        ("package://pkg/meshes/tetra.obj", vec![("pkg", pkg.as_path())]),
        ("my_robot/meshes/tetra.stl", vec![]),
    ] {
        let geom = format!(r#"<mesh filename="{file}" scale="2 2 2"/>"#);
        let (model, g) = load(dir.path(), &urdf_with(&geom), &packages).unwrap();
        let g = g.unwrap();
        // The tetrahedron scaled by 2, 0.5 m above l1's frame, which is 0.1 above the
        // base: its lowest corner at z = 0.6, the base box's top at z = 0.05.
        let mut sc = Scratch::new(&g);
        sc.place(&g, &model, &[0.3]);
        assert!(
            (sc.link_gap(&g, 0, 1) - 0.55).abs() < 1e-9,
            "{file}: {}",
            sc.link_gap(&g, 0, 1)
        );
    }
}

#[test]
fn urdf_mesh_errors_name_the_file_and_value() {
    let dir = temp_dir();
    let pkg = dir.path().join("my_robot");
    std::fs::create_dir_all(&pkg).unwrap();
    let mut stl = tetra_stl();
    stl.truncate(84 + 50 * 2);
    std::fs::write(pkg.join("cut.stl"), &stl).unwrap();
    // An absurdly large mesh: a sparse file one byte over the input policy's 64 MiB.
    let big = std::fs::File::create(pkg.join("big.stl")).unwrap();
    big.set_len(64 * 1024 * 1024 + 1).unwrap();
    let cases = [
        ("package://my_robot/big.stl", "big.stl"),
        ("package://my_robot/../../etc/passwd", "escapes package `my_robot`"),
        ("package://nowhere/a.stl", "package `nowhere` not found"),
        ("package://my_robot/missing.stl", "missing.stl"),
        (
            "package://my_robot/cut.stl",
            "header claims 4 triangles, the file holds 2",
        ),
        ("http://example.org/a.stl", "only package:// and file://"),
    ];
    for (file, want) in cases {
        let geom = format!(r#"<mesh filename="{file}"/>"#);
        let msg = load(dir.path(), &urdf_with(&geom), &[])
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(msg.contains(want), "{file}: {msg}");
        assert!(!msg.contains('\n'), "{msg}");
    }
    let msg = load(dir.path(), &urdf_with(r#"<sphere radius="-1"/>"#), &[])
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("link `l1` collision 1: radius -1 must be positive"),
        "{msg}"
    );
    let msg = load(
        dir.path(),
        &urdf_with(r#"<mesh filename="package://my_robot/cut.stl" scale="0 1 1"/>"#),
        &[],
    )
    .map(|_| ())
    .unwrap_err()
    .to_string();
    assert!(msg.contains("scale 0"), "{msg}");
}
