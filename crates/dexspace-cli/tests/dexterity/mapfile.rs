//! The `.dexmap` file (issue "Dexterity space"): save → load round trips bit for bit,
//! the layout is the documented one (read here by an independent parser with its own
//! FNV-1a), and every damaged, foreign, truncated or random file is an error naming
//! the problem — never a panic.
use crate::common;

use common::fnv1a;
use dexspace::dexterity::mapfile::{from_bytes, load, save, to_bytes};
use dexspace::dexterity::{
    self, DexterityMap, MAP_FORMAT_VERSION, MapCell, MapEffort, MapHeader, MapSettings, MapStats, NoProgress,
};
use dexspace::grid::GridKey;
use dexspace::io::policy::Outputs;
use dexspace::model::Model;
use proptest::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// A 2-prismatic + 1-revolute arm (tests/fixtures/small_ppr.toml).
fn small_arm() -> Model {
    common::fixture_robot("small_ppr.toml")
}

/// 1 m cubes, 5 000 samples, seed 3, the fast effort, numerical IK.
fn settings(attitudes: &str) -> MapSettings {
    common::sampled_settings(
        1.0,
        attitudes,
        5_000,
        3,
        MapEffort::Fast,
        dexspace::ik::IkMethod::Numeric,
    )
}

/// A built map with one bitset word per cube (27 attitudes).
fn built_map() -> &'static DexterityMap {
    static MAP: OnceLock<DexterityMap> = OnceLock::new();
    MAP.get_or_init(|| dexterity::build(&small_arm(), &settings("euler:120"), &NoProgress).unwrap())
}

/// A hand-made map with 125 attitudes (two words per cube), bits in both words.
fn synthetic_map() -> DexterityMap {
    let header = MapHeader::expected(&small_arm(), &settings("euler:72"));
    let stats = MapStats {
        ik_queries: 7,
        ik_searches: 8,
        ik_iterations: 9,
        analytic_pairs: 10,
        certificate_rejected: 11,
        rank_decided: 12,
        collision_blocked: 0,
    };
    let cells = vec![
        (
            MapCell {
                key: GridKey::new(1, -2, 3),
                samples: 4,
                reached: 0,
            },
            vec![0b1011, 1 << 60],
        ),
        (
            MapCell {
                key: GridKey::new(-1, 0, 0),
                samples: 1,
                reached: 0,
            },
            vec![u64::MAX, (1 << 61) - 1],
        ),
        (
            MapCell {
                key: GridKey::new(0, 0, 0),
                samples: 9,
                reached: 0,
            },
            vec![0, 0],
        ),
    ];
    DexterityMap::from_parts(header, stats, cells).unwrap()
}

/// `bytes` with the last 8 bytes replaced by a fresh checksum of the rest.
fn rechecksum(mut bytes: Vec<u8>) -> Vec<u8> {
    let body = bytes.len() - 8;
    let sum = fnv1a(&bytes[..body]);
    bytes[body..].copy_from_slice(&sum.to_le_bytes());
    bytes
}

fn err(bytes: &[u8]) -> String {
    match from_bytes(bytes, Path::new("test.dexmap")) {
        Ok(_) => panic!("accepted a bad file"),
        Err(e) => e.to_string(),
    }
}

fn assert_same_map(a: &DexterityMap, b: &DexterityMap) {
    assert_eq!(a.header(), b.header());
    assert_eq!(a.stats(), b.stats());
    assert_eq!(a.cells(), b.cells());
    for (n, c) in a.cells().iter().enumerate() {
        assert_eq!(a.cell_bits(n), b.cell_bits(n));
        assert_eq!(
            a.dexterity(c.key).unwrap().to_bits(),
            b.dexterity(c.key).unwrap().to_bits()
        );
    }
}

#[test]
fn fnv1a_matches_published_test_vectors() {
    assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
    assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
    assert_eq!(fnv1a(b"foobar"), 0x85944171f73967e8);
}

#[test]
fn save_then_load_is_bit_identical() {
    for map in [built_map().clone(), synthetic_map()] {
        // One folder per map: a loaded map is an input the run may not replace.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.dexmap");
        save(&map, &path, &Outputs::default()).unwrap();
        let on_disk = std::fs::read(&path).unwrap();
        assert_eq!(on_disk, to_bytes(&map));
        let loaded = load(&path).unwrap();
        assert_same_map(&map, &loaded);
        assert_eq!(to_bytes(&loaded), on_disk);
        // No temporary file is left beside the map.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("m.dexmap")]);
    }
    let m = built_map();
    assert!(m.len() > 5 && m.reachable_cells() > 0 && m.cells().iter().any(|c| c.reached < 27));
}

#[test]
fn synthetic_map_counts_bits_in_both_words() {
    let m = synthetic_map();
    assert_eq!(m.words_per_cell(), 2);
    // Cells are ordered by (k, j, i).
    let keys: Vec<GridKey> = m.cells().iter().map(|c| c.key).collect();
    assert_eq!(
        keys,
        vec![GridKey::new(-1, 0, 0), GridKey::new(0, 0, 0), GridKey::new(1, -2, 3)]
    );
    assert_eq!(m.dexterity(GridKey::new(1, -2, 3)), Some(4.0 / 125.0));
    assert_eq!(m.dexterity(GridKey::new(-1, 0, 0)), Some(1.0));
    assert_eq!(m.dexterity(GridKey::new(0, 0, 0)), Some(0.0));
    assert_eq!(m.dexterity(GridKey::new(5, 5, 5)), None);
    assert_eq!(m.reached(GridKey::new(1, -2, 3), 124), Some(true));
    assert_eq!(m.reached(GridKey::new(1, -2, 3), 2), Some(false));
    assert_eq!(m.reached(GridKey::new(1, -2, 3), 125), None);
}

/// Reads the file by the layout documented in `dexterity::mapfile`.
#[test]
fn layout_is_the_documented_one() {
    let map = synthetic_map();
    let b = to_bytes(&map);
    assert_eq!(&b[..8], b"DEXMAP\r\n");
    assert_eq!(u32::from_le_bytes(b[8..12].try_into().unwrap()), MAP_FORMAT_VERSION);
    let json_len = u64::from_le_bytes(b[12..20].try_into().unwrap()) as usize;
    let block: serde_json::Value = serde_json::from_slice(&b[20..20 + json_len]).unwrap();
    assert_eq!(block["header"]["attitude_count"], 125);
    assert_eq!(block["header"]["format_version"], MAP_FORMAT_VERSION);
    assert_eq!(block["stats"]["ik_queries"], 7);
    let mut at = 20 + json_len;
    let count = u64::from_le_bytes(b[at..at + 8].try_into().unwrap());
    let words = u32::from_le_bytes(b[at + 8..at + 12].try_into().unwrap());
    assert_eq!((count, words), (3, 2));
    at += 12;
    let i32_at = |p: usize| i32::from_le_bytes(b[p..p + 4].try_into().unwrap());
    let u64_at = |p: usize| u64::from_le_bytes(b[p..p + 8].try_into().unwrap());
    // Second cell in (k, j, i) order: key (0, 0, 0), 9 samples, empty bitset.
    let second = at + 32;
    assert_eq!((i32_at(second), i32_at(second + 4), i32_at(second + 8)), (0, 0, 0));
    assert_eq!(u32::from_le_bytes(b[second + 12..second + 16].try_into().unwrap()), 9);
    let third = at + 64;
    assert_eq!((i32_at(third), i32_at(third + 4), i32_at(third + 8)), (1, -2, 3));
    assert_eq!((u64_at(third + 16), u64_at(third + 24)), (0b1011, 1 << 60));
    assert_eq!(b.len(), at + 3 * 32 + 8);
    assert_eq!(u64_at(b.len() - 8), fnv1a(&b[..b.len() - 8]));
}

#[test]
fn every_flipped_byte_is_detected() {
    let good = to_bytes(built_map());
    for pos in 0..good.len() {
        let mut bad = good.clone();
        bad[pos] ^= 0x20;
        let e = err(&bad);
        if pos < 8 {
            assert!(e.contains("not a dexspace map file"), "byte {pos}: {e}");
        } else if pos < 12 {
            assert!(e.contains("version") && e.contains("not supported"), "byte {pos}: {e}");
        } else {
            assert!(e.contains("checksum"), "byte {pos}: {e}");
        }
        assert!(e.starts_with("test.dexmap: "), "{e}");
    }
}

#[test]
fn wrong_magic_is_not_a_map_file() {
    let mut b = to_bytes(built_map());
    b[0] = b'X';
    assert!(err(&b).contains("not a dexspace map file"));
    assert!(err(b"").contains("not a dexspace map file"));
    assert!(err(b"DEXMA").contains("not a dexspace map file"));
    assert!(err(b"P6\n3 2\n255\n").contains("not a dexspace map file"));
    assert!(err(b"{\"voxels\": 3}").contains("not a dexspace map file"));
}

#[test]
fn another_format_version_is_a_clear_error() {
    for version in [0, MAP_FORMAT_VERSION + 1, u32::MAX] {
        let mut b = to_bytes(built_map());
        b[8..12].copy_from_slice(&version.to_le_bytes());
        let b = rechecksum(b);
        let e = err(&b);
        assert!(
            e.contains(&format!("version {version}")) && e.contains("not supported") && e.contains("rebuild"),
            "{e}"
        );
    }
}

#[test]
fn every_truncation_is_an_error() {
    let good = to_bytes(built_map());
    for len in 0..good.len() {
        let e = err(&good[..len]);
        assert!(
            e.contains("not a dexspace map file") || e.contains("truncated") || e.contains("checksum"),
            "{len}: {e}"
        );
    }
    // Extra bytes are caught too.
    let mut longer = good.clone();
    longer.extend_from_slice(&[0; 8]);
    err(&longer);
}

/// Rebuilds a file around `json` and a raw cell table, with a valid checksum, so
/// the parser's checks past the checksum are reached.
fn craft(json: &[u8], count: u64, words: u32, table: &[u8]) -> Vec<u8> {
    let mut b = b"DEXMAP\r\n".to_vec();
    b.extend_from_slice(&MAP_FORMAT_VERSION.to_le_bytes());
    b.extend_from_slice(&(json.len() as u64).to_le_bytes());
    b.extend_from_slice(json);
    b.extend_from_slice(&count.to_le_bytes());
    b.extend_from_slice(&words.to_le_bytes());
    b.extend_from_slice(table);
    b.extend_from_slice(&[0; 8]);
    rechecksum(b)
}

fn header_json(map: &DexterityMap) -> Vec<u8> {
    serde_json::to_vec(&serde_json::json!({"header": map.header(), "stats": map.stats()})).unwrap()
}

fn cell_bytes(key: [i32; 3], samples: u32, bits: &[u64]) -> Vec<u8> {
    let mut out = Vec::new();
    for v in key {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&samples.to_le_bytes());
    for w in bits {
        out.extend_from_slice(&w.to_le_bytes());
    }
    out
}

#[test]
fn crafted_files_with_valid_checksums_are_checked_field_by_field() {
    let map = synthetic_map();
    let json = header_json(&map);
    let one = cell_bytes([0, 0, 0], 1, &[1, 0]);
    // The crafted file itself loads.
    let ok = from_bytes(&craft(&json, 1, 2, &one), Path::new("x")).unwrap();
    assert_eq!(ok.dexterity(GridKey::new(0, 0, 0)), Some(1.0 / 125.0));

    assert!(err(&craft(b"{not json", 1, 2, &one)).contains("malformed map header"));
    assert!(err(&craft(b"{}", 1, 2, &one)).contains("malformed map header"));
    assert!(err(&craft(&json, 1, 1, &cell_bytes([0, 0, 0], 1, &[1]))).contains("bitset width"));
    // Counts that do not match the bytes present, including absurd ones that would
    // ask for gigabytes if believed.
    for (count, words) in [(2, 2), (0, 2), (u64::MAX, 2), (1 << 40, 2)] {
        let e = err(&craft(&json, count, words, &one));
        assert!(e.contains("truncated") || e.contains("does not match"), "{count}: {e}");
    }
    let mut huge = map.header().clone();
    huge.attitude_count = 64 * u32::MAX as usize;
    let huge_json = serde_json::to_vec(&serde_json::json!({"header": huge, "stats": map.stats()})).unwrap();
    let e = err(&craft(&huge_json, 1, u32::MAX, &one));
    assert!(e.contains("does not match"), "{e}");
    // The same cube twice.
    let twice = [one.clone(), one.clone()].concat();
    assert!(err(&craft(&json, 2, 2, &twice)).contains("twice"));
    // A bit past the 125th attitude.
    let past = cell_bytes([0, 0, 0], 1, &[0, 1 << 61]);
    assert!(err(&craft(&json, 1, 2, &past)).contains("beyond the attitude count"));
    // Keys so far apart that the bounding grid would be enormous.
    let far = [
        cell_bytes([-2_000_000_000, 0, 0], 1, &[0, 0]),
        cell_bytes([0, 2_000_000_000, 2_000_000_000], 1, &[0, 0]),
    ]
    .concat();
    assert!(err(&craft(&json, 2, 2, &far)).contains("cubes"));
    // A header claiming another format version than the file.
    let mut other = map.header().clone();
    other.format_version = MAP_FORMAT_VERSION + 1;
    let other_json = serde_json::to_vec(&serde_json::json!({"header": other, "stats": map.stats()})).unwrap();
    assert!(err(&craft(&other_json, 1, 2, &one)).contains("version"));
}

#[test]
fn unreadable_path_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.dexmap");
    let e = load(&missing).unwrap_err().to_string();
    assert!(e.contains("nope.dexmap") && e.contains("cannot read map"), "{e}");
    let e = load(dir.path()).unwrap_err().to_string();
    assert!(e.contains("is a directory, not a map file"), "{e}");
    let e = save(
        built_map(),
        &dir.path().join("no/such/dir/m.dexmap"),
        &Outputs::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("does not exist"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        prop_assert!(from_bytes(&bytes, Path::new("r")).is_err());
    }

    #[test]
    fn random_bodies_behind_the_magic_never_panic(body in proptest::collection::vec(any::<u8>(), 0..512), version_ok in any::<bool>()) {
        let mut b = b"DEXMAP\r\n".to_vec();
        if version_ok {
            b.extend_from_slice(&MAP_FORMAT_VERSION.to_le_bytes());
        }
        b.extend_from_slice(&body);
        b.extend_from_slice(&[0; 8]);
        let b = rechecksum(b);
        prop_assert!(from_bytes(&b, Path::new("r")).is_err());
    }

    #[test]
    fn random_cell_tables_never_panic(
        count in 0u64..6,
        words in 0u32..4,
        table in proptest::collection::vec(any::<u8>(), 0..256),
    ) {
        let json = header_json(&synthetic_map());
        let b = craft(&json, count, words, &table);
        // Random tables may happen to be valid; the point is that nothing panics.
        let _ = from_bytes(&b, Path::new("r"));
    }

    #[test]
    fn damaged_real_files_are_errors(cut in 0usize..4000, pos in 0usize..4000, flip in 1u8..=255) {
        let good = to_bytes(built_map());
        let mut bad = good.clone();
        let pos = pos % good.len();
        bad[pos] ^= flip;
        prop_assert!(from_bytes(&bad, Path::new("r")).is_err());
        let cut = cut % good.len();
        prop_assert!(from_bytes(&good[..cut], Path::new("r")).is_err());
    }
}

#[test]
fn same_settings_give_byte_identical_files_whatever_the_thread_count() {
    // Content identity: nothing run-dependent (build time, thread count) is saved.
    let dir = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for threads in [1, 2] {
        let map = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| dexterity::build(&small_arm(), &settings("euler:120"), &NoProgress).unwrap());
        let path = dir.path().join(format!("t{threads}.dexmap"));
        save(&map, &path, &Outputs::default()).unwrap();
        files.push(std::fs::read(&path).unwrap());
    }
    assert!(files[0].len() > 100);
    assert!(files[0] == files[1], "the files of 1 and 2 threads differ");
    // And another seed gives another file.
    let mut other = settings("euler:120");
    other.seed += 1;
    let map = dexterity::build(&small_arm(), &other, &NoProgress).unwrap();
    assert_ne!(to_bytes(&map), files[0]);
}

#[test]
fn a_header_whose_attitude_set_does_not_match_its_fingerprint_is_refused() {
    let map = synthetic_map();
    let mut forged = map.header();
    forged.attitude_fingerprint = "0000000000000000".into();
    let json = serde_json::to_vec(&serde_json::json!({"header": forged, "stats": map.stats()})).unwrap();
    let e = err(&craft(&json, 1, 2, &cell_bytes([0, 0, 0], 1, &[1, 0])));
    assert!(e.contains("does not match") && e.contains("euler:72"), "{e}");
}
