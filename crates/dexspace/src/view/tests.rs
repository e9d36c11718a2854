use super::*;
use crate::attitude::AttitudeSet;
use crate::dexterity::{MapCell, MapHeader, MapSettings, MapStats};
use crate::grid::GridKey;
use crate::model::Model;

/// A hand-made map: three cubes of 0.5 m with the 27 attitudes of the 120° Euler grid.
pub(crate) fn tiny_map() -> DexterityMap {
    let model = Model::load("paper-7r").unwrap();
    let settings = MapSettings {
        voxel: crate::grid::VoxelSize::new(0.5).unwrap(),
        attitudes: AttitudeSet::euler_grid(120.0).unwrap(),
        samples: 1,
        seed: 1,
        effort: crate::dexterity::MapEffort::Fast,
        workspace: crate::dexterity::WorkspaceMode::Sampled,
        ik: MapSettings::default_ik(),
        method: crate::ik::IkMethod::Numeric,
        collision: None,
    };
    let header = MapHeader::expected(&model, &settings);
    let cell = |i, j, k| MapCell {
        key: GridKey::new(i, j, k),
        samples: 1,
        reached: 0,
    };
    // Cube (1, 0, 0): attitudes 0, 5 and 26; cube (0, 2, -1): none; cube (-3, 0, 4): all.
    let cells = vec![
        (cell(1, 0, 0), vec![1 | 1 << 5 | 1 << 26]),
        (cell(0, 2, -1), vec![0]),
        (cell(-3, 0, 4), vec![(1 << 27) - 1]),
    ];
    DexterityMap::from_parts(header, MapStats::default(), cells).unwrap()
}

/// The JSON object embedded in a page.
fn embedded_json(html: &str) -> serde_json::Value {
    let start = html
        .find(r#"<script type="application/json" id="dexspace-data">"#)
        .unwrap();
    let rest = &html[start..];
    let open = rest.find('>').unwrap() + 1;
    let close = rest.find("</script>").unwrap();
    serde_json::from_str(&rest[open..close]).unwrap()
}

/// A slow base64 decoder, written from RFC 4648 independently of the encoder.
fn decode64(text: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let mut bits = String::new();
    for c in text.bytes().filter(|&c| c != b'=') {
        bits.push_str(&format!("{:06b}", value(c)));
    }
    bits.as_bytes()
        .chunks(8)
        .filter(|c| c.len() == 8)
        .map(|c| u8::from_str_radix(std::str::from_utf8(c).unwrap(), 2).unwrap())
        .collect()
}

fn decode_f32(text: &str) -> Vec<f32> {
    decode64(text)
        .chunks(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

fn input(map: &DexterityMap) -> ViewerInput<'_> {
    ViewerInput {
        map,
        title: "tiny <map> & co".into(),
        plans: vec![PlanPath {
            name: "p".into(),
            points: vec![[0.5, 0.0, 0.0], [0.5, 1.0, 0.0], [0.5, 1.0, 2.0]],
        }],
        trajectory: None,
        colour_by_quality: false,
        collision: None,
    }
}

#[test]
fn page_embeds_the_map_cubes_dexterity_and_reached_bits() {
    let map = tiny_map();
    let html = render_html(&input(&map)).unwrap();
    let v = embedded_json(&html);
    assert_eq!(v["format"], VIEWER_DATA_VERSION);
    assert_eq!(v["cubes"]["count"], 3);
    assert_eq!(v["attitudes"]["count"], 27);
    assert_eq!(v["cubes"]["bytes_per_cube"], 4);
    let centres = decode_f32(v["cubes"]["centres"].as_str().unwrap());
    let dex = decode_f32(v["cubes"]["dexterity"].as_str().unwrap());
    let reached = decode64(v["cubes"]["reached"].as_str().unwrap());
    assert_eq!(centres.len(), 9);
    // Every cube of the map is in the page once, at key · voxel, with D = reached / 27
    // and the hand-set bits.
    let expected: [([f32; 3], &[usize]); 3] = [
        ([0.5, 0.0, 0.0], &[0, 5, 26]),
        ([0.0, 1.0, -0.5], &[]),
        ([-1.5, 0.0, 2.0], &[]),
    ];
    for (centre, bits) in expected {
        let n = (0..3)
            .find(|&n| centres[3 * n..3 * n + 3] == centre)
            .expect("cube present");
        let all = centre[0] < 0.0;
        let count = if all { 27 } else { bits.len() };
        assert!((dex[n] - count as f32 / 27.0).abs() < 1e-7);
        for a in 0..27 {
            let bit = reached[4 * n + a / 8] >> (a % 8) & 1 == 1;
            assert_eq!(bit, all || bits.contains(&a), "cube {n} attitude {a}");
        }
    }
    // Attitude 5 of the 120° grid is (alpha, beta, gamma) = (0°, 120°, 240°) (index
    // (ia·3 + ib)·3 + ig), and its tool z-axis is the third column of Rz·Ry·Rx.
    let euler = decode_f32(v["attitudes"]["euler_deg"].as_str().unwrap());
    assert_eq!(&euler[15..18], &[0.0, 120.0, 240.0]);
    let z = decode_f32(v["attitudes"]["tool_z"].as_str().unwrap());
    // Ry(120°)·Rx(240°)·e_z = (sin120·cos240, -sin240, cos120·cos240).
    let (b, g) = (120f64.to_radians(), 240f64.to_radians());
    let want = [b.sin() * g.cos(), -g.sin(), b.cos() * g.cos()];
    for k in 0..3 {
        assert!(
            (f64::from(z[15 + k]) - want[k]).abs() < 1e-6,
            "{:?} vs {want:?}",
            &z[15..18]
        );
    }
    assert_eq!(v["bounds"], serde_json::json!([[-1.5, 0.0, -0.5], [0.5, 1.0, 2.0]]));
    assert!((v["plans"][0]["length"].as_f64().unwrap() - 3.0).abs() < 1e-12);
    assert_eq!(v["colormap"][0], "#440154");
    assert_eq!(v["colormap"][COLORMAP_STOPS - 1], "#fde725");
}

#[test]
fn page_is_self_contained_and_escapes_the_title() {
    let map = tiny_map();
    let html = render_html(&input(&map)).unwrap();
    for slot in [SLOT_TITLE, SLOT_THREE, SLOT_DATA, SLOT_VIEWER] {
        assert!(!html.contains(slot), "slot {slot} left in the page");
    }
    assert!(html.contains("<title>dexspace viewer: tiny &lt;map&gt; &amp; co</title>"));
    // No network: nothing is loaded from elsewhere.
    for needle in ["src=\"http", "href=\"http", "import(", "<link"] {
        assert!(!html.contains(needle), "page refers to `{needle}`");
    }
    // The scripts close where they should: 4 <script> elements, 4 closings (an early
    // `</script` in the bundle or the data would end one too soon).
    let lower = html.to_ascii_lowercase();
    assert_eq!(lower.matches("<script").count(), 4);
    assert_eq!(lower.matches("</script").count(), 4);
    assert!(html.contains("MIT licence"));
}

#[test]
fn a_title_cannot_close_the_data_script() {
    let map = tiny_map();
    let mut i = input(&map);
    i.plans[0].name = "</script><script>alert(1)</script>".into();
    let html = render_html(&i).unwrap();
    assert_eq!(html.matches("</script>").count(), 4);
    assert_eq!(
        embedded_json(&html)["plans"][0]["name"],
        "</script><script>alert(1)</script>"
    );
}

#[test]
fn empty_or_non_finite_plans_are_refused() {
    let map = tiny_map();
    let mut i = input(&map);
    i.plans[0].points.clear();
    assert!(matches!(render_html(&i), Err(ViewError::Plan(_))));
    i.plans[0].points = vec![[0.0, f64::NAN, 0.0]];
    assert!(matches!(render_html(&i), Err(ViewError::Plan(_))));
}

#[test]
fn write_html_writes_the_rendered_page() {
    let map = tiny_map();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v.html");
    let outputs = crate::io::policy::Outputs::default();
    write_html(&path, &input(&map), &outputs).unwrap();
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        render_html(&input(&map)).unwrap()
    );
    let missing = dir.path().join("no/such/dir/v.html");
    assert!(matches!(
        write_html(&missing, &input(&map), &outputs),
        Err(ViewError::Io(_))
    ));
}

/// `colour_by_quality` puts the map's quality into the page; without it (or without a
/// quality) the page has no `quality` key, so older pages keep their data.
#[test]
fn page_carries_the_quality_only_when_coloured_by_it() {
    use crate::dexterity::{MapQuality, QualityMeasure, QualitySpec};
    let plain = tiny_map();
    for by in [false, true] {
        let page = ViewerInput {
            colour_by_quality: by,
            ..input(&plain)
        };
        assert!(
            embedded_json(&render_html(&page).unwrap())["cubes"]
                .get("quality")
                .is_none()
        );
    }
    let spec = QualitySpec {
        measure: QualityMeasure::FaultTolerance,
        rows: "position".into(),
    };
    let values = vec![0.25, Real::NAN, 0.75];
    let map = tiny_map().with_quality(MapQuality { spec, values }).unwrap();
    let v = embedded_json(
        &render_html(&ViewerInput {
            colour_by_quality: true,
            ..input(&map)
        })
        .unwrap(),
    );
    let q = &v["cubes"]["quality"];
    assert_eq!(q["label"], "fault-tolerance (rows position)");
    assert_eq!(q["symbol"], "k");
    assert_eq!((q["low"].as_f64(), q["high"].as_f64()), (Some(0.25), Some(0.75)));
    let got = decode_f32(q["values"].as_str().unwrap());
    assert_eq!(got[0], 0.25);
    assert!(got[1].is_nan());
    assert_eq!(got[2], 0.75);
}

/// Lines of the viewer's script that are the collision part's hooks.
const HOOK_LINES: usize = 3;

#[test]
fn pages_without_collision_data_carry_neither_its_script_nor_its_hooks() {
    let map = tiny_map();
    let html = render_html(&input(&map)).unwrap();
    assert!(embedded_json(&html).get("collision").is_none());
    assert!(!html.contains("collision"), "a page without collision data mentions it");
    let hooks = VIEWER_JS.lines().filter(|l| l.ends_with(COLLISION_HOOK)).count();
    assert_eq!(hooks, HOOK_LINES);
    let plain = viewer_script(false);
    assert_eq!(plain.lines().count(), VIEWER_JS.lines().count() - HOOK_LINES);
    assert!(html.contains(&plain));
    let with = viewer_script(true);
    assert!(with.starts_with(COLLISION_JS));
    assert_eq!(with.matches("collision.pose(").count(), 2);
    assert!(!with.contains("@collision"));
}

fn ur5_collision() -> (Model, crate::collision::RobotGeometry) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/ur5-collision.toml");
    let model = Model::load(path.to_str().unwrap()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let geometry = crate::collision::toml_geometry(&text, "ur5-collision.toml", &model)
        .unwrap()
        .unwrap();
    (model, geometry)
}

#[test]
fn collision_data_lists_each_obstacle_and_poses_the_links_at_the_default_configuration() {
    let scene = crate::collision::parse_scene(
        "[[obstacles]]\nname = \"ball </script><!-- <1>\"\nkind = \"sphere\"\nradius = 0.1\nxyz = [1, 2, 3]\nzyx = [90, 0, 0]\nmargin = 0.05\n\
         [[obstacles]]\nkind = \"half-space\"\nxyz = [0, 0, -0.5]\n",
        "scene.toml",
        std::path::Path::new("."),
    )
    .unwrap();
    let (model, geometry) = ur5_collision();
    let arm = crate::fault::lock_one(&model, 5, 0.0).unwrap();
    let map = tiny_map();
    let page = ViewerInput {
        collision: Some(CollisionView {
            geometry: Some(geometry),
            arm: Some(arm),
            scene,
        }),
        ..input(&map)
    };
    let v = embedded_json(&render_html(&page).unwrap());
    let c = &v["collision"];
    let o = c["obstacles"].as_array().unwrap();
    assert_eq!(o.len(), 2);
    assert_eq!(o[0]["name"], "ball </script><!-- <1>");
    assert_eq!(o[0]["kind"], "sphere");
    assert_eq!(o[0]["radius"], 0.1);
    assert_eq!(o[0]["margin"], 0.05);
    assert_eq!(o[0]["xyz"], serde_json::json!([1.0, 2.0, 3.0]));
    // Rz(90°) as a quaternion: (0, 0, sin 45°, cos 45°).
    let q: Vec<f64> = o[0]["quaternion"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    for (got, want) in q.iter().zip([0.0, 0.0, h, h]) {
        assert!((got - want).abs() < 1e-12, "{q:?}");
    }
    assert!((o[0]["zyx"][0].as_f64().unwrap() - 90.0).abs() < 1e-9);
    assert_eq!(o[1]["name"], "obstacle 2");
    assert_eq!(o[1]["kind"], "half-space");
    assert_eq!(o[1]["xyz"], serde_json::json!([0.0, 0.0, -0.5]));
    // Six capsule links on frames 1 … 6 (one per DH row), posed once.
    let links = c["links"].as_array().unwrap();
    assert_eq!(links.len(), 6);
    for (i, l) in links.iter().enumerate() {
        assert_eq!(l["frame"], i + 1);
        assert_eq!(l["bodies"][0]["kind"], "capsule");
    }
    assert_eq!(c["frames"], 8);
    assert_eq!(c["count"], 1);
    assert_eq!(c["posed_at"], "default");
    let poses = decode_f32(c["poses"].as_str().unwrap());
    assert_eq!(poses.len(), 8 * 7);
    // Standard DH: frame 0 is the base and frame 1 joint 1's frame after its motion
    // Rz(q1), both the identity at q = 0; frame 2 is then Rz(0)·Tz(d1 = 0.089159)·
    // Rx(alpha1 = 90°), the quaternion (sin 45°, 0, 0, cos 45°).
    let identity = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let want2 = [0.0, 0.0, 0.089159, h, 0.0, 0.0, h];
    for (k, want) in identity.iter().chain(&identity).chain(&want2).enumerate() {
        assert!(
            (f64::from(poses[k]) - want).abs() < 1e-6,
            "pose value {k}: {}",
            poses[k]
        );
    }
    // The page carries the collision script and its hooks; a name cannot end the data's
    // script element or open a comment in it (the page sets names as text, never HTML).
    let html = render_html(&page).unwrap();
    assert!(html.contains("function dexspaceCollision") && html.contains("collision.pose(0);"));
    assert!(
        !html.contains("ball </script>") && !html.contains("<!--"),
        "a name from a file is in the page unescaped"
    );
}

#[test]
fn link_shapes_follow_a_trajectory_and_a_mesh_is_drawn_as_its_hull() {
    let (model, geometry) = ur5_collision();
    let q1 = vec![0.0; 6];
    let mut q2 = vec![0.0; 6];
    q2[0] = std::f64::consts::FRAC_PI_2;
    let t = ArmTrajectory::new(&model, &model, "t", [(0.0, q1), (0.1, q2)]).unwrap();
    let cube: Vec<crate::math::Vector3<Real>> = (0..8)
        .map(|i| crate::math::Vector3::new((i & 1) as Real, (i >> 1 & 1) as Real, (i >> 2) as Real))
        .collect();
    let mut scene = crate::collision::Scene::default();
    scene.add_floor(-1.0).unwrap();
    let hull = crate::collision::Shape::convex(&cube).unwrap();
    let map = tiny_map();
    let page = ViewerInput {
        trajectory: Some(t),
        collision: Some(CollisionView {
            geometry: Some(geometry),
            arm: None,
            scene,
        }),
        ..input(&map)
    };
    let v = embedded_json(&render_html(&page).unwrap());
    let c = &v["collision"];
    assert_eq!(c["posed_at"], "trajectory");
    assert_eq!(c["count"], 2);
    let poses = decode_f32(c["poses"].as_str().unwrap());
    assert_eq!(poses.len(), 2 * 8 * 7);
    // Sample 2 turns joint 1 by 90° about z: frame 2 is Rz(90°)·Tz(d1)·Rx(90°), whose
    // quaternion is (cos 45°, 0, 0, sin 45°)·(cos 45°, sin 45°, 0, 0) = ½(1, 1, 1, 1)
    // (w first), written x, y, z, w.
    let f2 = &poses[8 * 7 + 14..8 * 7 + 21];
    for (k, want) in [0.0, 0.0, 0.089159, 0.5, 0.5, 0.5, 0.5].iter().enumerate() {
        assert!((f64::from(f2[k]) - want).abs() < 1e-6, "{f2:?}");
    }
    assert_eq!(c["obstacles"][0]["name"], "floor");
    // A cube's hull: 8 vertices, 12 triangles.
    let (vertices, triangles) = match &hull {
        crate::collision::Shape::Convex { points } => hull_triangles(points),
        _ => unreachable!(),
    };
    assert_eq!((vertices.len(), triangles.len()), (8, 12));
}
