//! `view` draws the scene and the link geometry (issue 24 item 4): the page's embedded
//! data lists every obstacle with its pose and size as the scene file states them, and
//! the robot's links on their frames; a page without either is the page of before.
//! And the bad collision inputs of issue 24's "Must show" through the CLI: one error
//! line naming the file, field and value, exit 2, no page written.
use crate::common;

use common::{CELL_SCENE as CELL, UR5_COLLISION as UR5, rejects_leaving, succeeds, temp_dir, write_file};
use serde_json::{Value, json};
use std::path::Path;

/// A map of the capsule UR5: small and fast.
fn ur5_map(dir: &Path) -> String {
    let map = dir.join("ur5.dexmap").to_str().unwrap().to_string();
    common::ur5_collision_map(&map, "500");
    map
}

/// The JSON object embedded in a page.
fn embedded(html: &str) -> Value {
    let start = html.find(r#"id="dexspace-data">"#).expect("the data element") + r#"id="dexspace-data">"#.len();
    let end = start + html[start..].find("</script>").unwrap();
    serde_json::from_str(&html[start..end]).unwrap()
}

fn close(v: &Value, want: &[f64]) -> bool {
    let got: Vec<f64> = v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    got.len() == want.len() && got.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-12)
}

#[test]
fn view_lists_the_cells_obstacles_with_pose_and_size_and_the_ur5s_links() {
    let dir = temp_dir();
    let map = ur5_map(dir.path());
    let out = dir.path().join("cell.html");
    let said = succeeds(&[
        "view",
        "--map",
        &map,
        "--robot",
        UR5,
        "--scene",
        CELL,
        "--floor",
        "-0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(said.contains("3 obstacles, 6 links with shapes"), "{said}");
    let v = embedded(&std::fs::read_to_string(&out).unwrap());
    let c = &v["collision"];
    let o = c["obstacles"].as_array().unwrap();
    assert_eq!(o.len(), 3);
    // robots/cell-scene.toml: the table top and the box, as the file writes them.
    assert_eq!((&o[0]["name"], &o[0]["kind"]), (&json!("table"), &json!("box")));
    assert!(close(&o[0]["size"], &[1.2, 1.2, 0.05]) && close(&o[0]["xyz"], &[0.3, 0.0, -0.025]));
    assert_eq!(o[0]["margin"], 0.0);
    assert_eq!((&o[1]["name"], &o[1]["kind"]), (&json!("box"), &json!("box")));
    assert!(close(&o[1]["size"], &[0.2, 0.3, 0.3]) && close(&o[1]["xyz"], &[0.45, 0.3, 0.15]));
    assert_eq!(o[1]["margin"], 0.02);
    for obstacle in &o[..2] {
        assert!(close(&obstacle["quaternion"], &[0.0, 0.0, 0.0, 1.0]), "{obstacle}");
    }
    // --floor -0.05: the half-space below z = -0.05.
    assert_eq!((&o[2]["name"], &o[2]["kind"]), (&json!("floor"), &json!("half-space")));
    assert!(close(&o[2]["xyz"], &[0.0, 0.0, -0.05]));
    // The UR5's six capsules, one per DH row, on frames 1 … 6, at the default pose.
    let links = c["links"].as_array().unwrap();
    let names: Vec<&str> = links.iter().map(|l| l["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["link1", "link2", "link3", "link4", "link5", "link6"]);
    // Row 1's capsule: radius 0.075 (the file), over d1 = 0.089159 m along z.
    let b = &links[0]["bodies"][0];
    assert_eq!((&b["kind"], &b["radius"]), (&json!("capsule"), &json!(0.075)));
    assert!((b["length"].as_f64().unwrap() - 0.089159).abs() < 1e-12, "{b}");
    assert_eq!(
        (&c["posed_at"], &c["count"], &c["frames"]),
        (&json!("default"), &json!(1), &json!(8))
    );
}

#[test]
fn view_writes_every_obstacle_kind_with_its_rotation_and_a_meshs_hull() {
    let dir = temp_dir();
    let map = ur5_map(dir.path());
    // A tetrahedron (ASCII STL): its hull is itself, 4 vertices and 4 triangles.
    write_file(
        dir.path(),
        "tetra.stl",
        "solid t\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\nendloop\nendfacet\n\
         facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\nendloop\nendfacet\n\
         facet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\nvertex 0 1 0\nendloop\nendfacet\n\
         facet normal 0 0 0\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\nendloop\nendfacet\nendsolid t\n",
    );
    let scene = write_file(
        dir.path(),
        "all.toml",
        "[[obstacles]]\nkind = \"sphere\"\nradius = 0.1\nxyz = [0.5, 0, 0.2]\n\
         [[obstacles]]\nkind = \"capsule\"\nradius = 0.05\nlength = 0.4\nxyz = [0, 0.5, 0.2]\nzyx = [0, 90, 0]\n\
         [[obstacles]]\nkind = \"cylinder\"\nradius = 0.05\nlength = 0.3\nxyz = [0, -0.5, 0.2]\nzyx = [180, 0, 0]\nmargin = 0.01\n\
         [[obstacles]]\nkind = \"mesh\"\nfile = \"tetra.stl\"\nscale = [0.1, 0.1, 0.1]\nxyz = [-0.5, 0, 0]\n\
         [[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, -0.1]\nzyx = [0, 0, 90]\n",
    );
    let out = dir.path().join("all.html");
    succeeds(&[
        "view",
        "--map",
        &map,
        "--robot",
        UR5,
        "--scene",
        &scene,
        "--out",
        out.to_str().unwrap(),
    ]);
    let v = embedded(&std::fs::read_to_string(&out).unwrap());
    let o = v["collision"]["obstacles"].as_array().unwrap();
    let kinds: Vec<&str> = o.iter().map(|x| x["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["sphere", "capsule", "cylinder", "convex", "half-space"]);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert_eq!(o[0]["radius"], 0.1);
    // Ry(90°) = (0, sin 45°, 0, cos 45°); Rz(180°) = (0, 0, 1, 0); Rx(90°) = (sin 45°, 0, 0, cos 45°).
    assert!(close(&o[1]["quaternion"], &[0.0, h, 0.0, h]), "{}", o[1]);
    assert_eq!((&o[1]["radius"], &o[1]["length"]), (&json!(0.05), &json!(0.4)));
    assert!(close(&o[2]["quaternion"], &[0.0, 0.0, 1.0, 0.0]), "{}", o[2]);
    assert_eq!((&o[2]["length"], &o[2]["margin"]), (&json!(0.3), &json!(0.01)));
    assert!(close(&o[4]["quaternion"], &[h, 0.0, 0.0, h]), "{}", o[4]);
    assert!(close(&o[4]["zyx"], &[0.0, 0.0, 90.0]), "{}", o[4]);
    // The mesh: 4 float32 vertices (48 bytes, 64 base64 characters) and 4 uint32
    // triangles (48 bytes).
    assert_eq!(o[3]["vertices"].as_str().unwrap().len(), 64);
    assert_eq!(o[3]["triangles"].as_str().unwrap().len(), 64);
    assert!(close(&o[3]["xyz"], &[-0.5, 0.0, 0.0]));
}

#[test]
fn view_without_scene_or_geometry_writes_the_page_of_before() {
    let dir = temp_dir();
    let map = dir.path().join("j6.dexmap").to_str().unwrap().to_string();
    succeeds(&[
        "map",
        "--lock",
        "6=149",
        "--voxel",
        "2",
        "--step",
        "120",
        "--samples",
        "2000",
        "--quiet",
        "--out",
        &map,
    ]);
    let out = dir.path().join("v.html");
    let said = succeeds(&["view", "--map", &map, "--out", out.to_str().unwrap()]);
    assert!(!said.contains("obstacles"), "{said}");
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(embedded(&html).get("collision").is_none());
    assert!(!html.contains("collision"), "the paper arm's page mentions collisions");
    // A floor alone is drawn for the paper arm too (it has no link shapes).
    let said = succeeds(&[
        "view",
        "--map",
        &map,
        "--floor",
        "0",
        "--out",
        out.to_str().unwrap(),
        "--force",
    ]);
    assert!(said.contains("1 obstacles, 0 links with shapes"), "{said}");
    let c = &embedded(&std::fs::read_to_string(&out).unwrap())["collision"];
    assert_eq!(
        (
            c["obstacles"].as_array().unwrap().len(),
            c["links"].as_array().unwrap().len()
        ),
        (1, 0)
    );
}

/// `view --scene FILE` with a bad scene: one line naming each needle, exit 2, no page.
fn bad_scene(dir: &Path, map: &str, text: &str, needles: &[&str]) {
    let scene = write_file(dir, "bad.toml", text);
    let out = dir.join("bad.html");
    let args = [
        "view",
        "--map",
        map,
        "--robot",
        UR5,
        "--scene",
        &scene,
        "--out",
        out.to_str().unwrap(),
    ];
    rejects_leaving(&args, needles, &[&out]);
}

#[test]
fn bad_scenes_and_meshes_are_one_line_naming_file_field_and_value() {
    let dir = temp_dir();
    let d = dir.path();
    let map = ur5_map(d);
    let field = "bad.toml: field `obstacles[1].";
    bad_scene(
        d,
        &map,
        "[[obstacles]]\nkind = \"box\"\nsize = [1, 1, 1]\nxyz = [nan, 0, 0]\n",
        &[&format!("{field}xyz`"), "NaN"],
    );
    bad_scene(
        d,
        &map,
        "[[obstacles]]\nkind = \"sphere\"\nradius = nan\n",
        &[&format!("{field}radius`"), "NaN"],
    );
    bad_scene(
        d,
        &map,
        "[[obstacles]]\nkind = \"box\"\nsize = [0.5, -1, 1]\n",
        &[&format!("{field}size`"), "-1 must be positive"],
    );
    bad_scene(
        d,
        &map,
        "[[obstacles]]\nkind = \"cone\"\n",
        &[&format!("{field}kind`"), "unknown kind `cone`"],
    );
    // Meshes: missing, truncated (a binary STL whose header claims 4 triangles and holds
    // 2), absurdly large (a sparse file one byte over the input policy's 64 MiB).
    let mut stl = vec![0u8; 80];
    stl.extend(4u32.to_le_bytes());
    stl.extend(vec![0u8; 50 * 2]);
    std::fs::write(d.join("cut.stl"), &stl).unwrap();
    std::fs::File::create(d.join("big.stl"))
        .unwrap()
        .set_len(64 * 1024 * 1024 + 1)
        .unwrap();
    let mesh = |file: &str| format!("[[obstacles]]\nkind = \"mesh\"\nfile = \"{file}\"\n");
    bad_scene(
        d,
        &map,
        &mesh("missing.stl"),
        &[&format!("{field}file`"), "missing.stl"],
    );
    bad_scene(
        d,
        &map,
        &mesh("cut.stl"),
        &[
            &format!("{field}file`"),
            "cut.stl",
            "claims 4 triangles, the file holds 2",
        ],
    );
    bad_scene(d, &map, &mesh("big.stl"), &[&format!("{field}file`"), "big.stl", "64"]);
}

#[test]
fn bad_robot_meshes_and_an_escaping_package_path_are_one_line() {
    let dir = temp_dir();
    let d = dir.path();
    let pkg = d.join("pkg");
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    let mut stl = vec![0u8; 80];
    stl.extend(4u32.to_le_bytes());
    stl.extend(vec![0u8; 50 * 2]);
    std::fs::write(pkg.join("meshes/cut.stl"), &stl).unwrap();
    std::fs::File::create(pkg.join("meshes/big.stl"))
        .unwrap()
        .set_len(64 * 1024 * 1024 + 1)
        .unwrap();
    // A symbolic link inside the package that points out of it.
    std::fs::write(d.join("outside.stl"), b"solid x\nendsolid x\n").unwrap();
    std::os::unix::fs::symlink(d.join("outside.stl"), pkg.join("meshes/link.stl")).unwrap();
    let package = format!("pkg={}", pkg.display());
    for (file, needles) in [
        ("package://pkg/meshes/missing.stl", vec!["missing.stl"]),
        (
            "package://pkg/meshes/cut.stl",
            vec!["cut.stl", "claims 4 triangles, the file holds 2"],
        ),
        ("package://pkg/meshes/big.stl", vec!["big.stl", "64"]),
        (
            "package://pkg/meshes/link.stl",
            vec!["link.stl", "escapes package `pkg`"],
        ),
    ] {
        let urdf = write_file(
            d,
            "r.urdf",
            &format!(
                r#"<robot name="r"><link name="base"/><joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
<link name="l1"><collision><geometry><mesh filename="{file}"/></geometry></collision></link></robot>"#
            ),
        );
        let mut needles = needles;
        needles.extend(["r.urdf", "link `l1`"]);
        rejects_leaving(
            &["robot", "--robot", &urdf, "--collision", "--package", &package],
            &needles,
            &[],
        );
    }
}
