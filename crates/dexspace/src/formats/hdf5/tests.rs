//! The structures against bytes derived by hand from the specification's tables;
//! tests/external/reuleaux.rs reads whole files back with h5py (the HDF5 library).

use super::chunks::{self, CHUNK_K};
use super::groups::{self, GroupTables};
use super::*;

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes(b[at..at + 2].try_into().unwrap())
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

#[test]
fn superblock_has_the_version_0_fields() {
    let root = GroupTables {
        header: 0x200,
        btree: 0x100,
        heap: 0x60,
    };
    let got = groups::superblock(0x1234, &root);
    let mut want = vec![0x89, b'H', b'D', b'F', b'\r', b'\n', 0x1a, b'\n'];
    want.extend([0, 0, 0, 0, 0, 8, 8, 0]); // versions, 8-byte offsets and lengths
    want.extend([4, 0, 16, 0, 0, 0, 0, 0]); // leaf K 4, internal K 16, flags 0
    want.extend([0; 8]); // base address
    want.extend([0xff; 8]); // no free-space info
    want.extend([0x34, 0x12, 0, 0, 0, 0, 0, 0]); // end of file
    want.extend([0xff; 8]); // no driver information
    want.extend([0; 8]); // root entry: name offset
    want.extend([0, 2, 0, 0, 0, 0, 0, 0]); // its object header
    want.extend([1, 0, 0, 0, 0, 0, 0, 0]); // cache type 1, reserved
    want.extend([0, 1, 0, 0, 0, 0, 0, 0, 0x60, 0, 0, 0, 0, 0, 0, 0]); // B-tree, heap
    assert_eq!(got, want);
    assert_eq!(got.len(), groups::SUPERBLOCK_SIZE);
}

#[test]
fn ieee_datatypes_match_the_specification() {
    // Class 1 version 1; bit fields 0x20 (little-endian, implied mantissa bit), sign
    // bit; size; offset 0, precision; exponent at 52 (23), 11 (8) bits; mantissa at
    // 0, 52 (23) bits; bias 1023 (127).
    let f64 = [0x11, 0x20, 63, 0, 8, 0, 0, 0, 0, 0, 64, 0, 52, 11, 0, 52, 0xff, 3, 0, 0];
    let f32 = [0x11, 0x20, 31, 0, 4, 0, 0, 0, 0, 0, 32, 0, 23, 8, 0, 23, 127, 0, 0, 0];
    assert_eq!(messages::datatype(Float::F64), f64);
    assert_eq!(messages::datatype(Float::F32), f32);
}

#[test]
fn dataspace_fill_and_layouts_match_the_specification() {
    let got = messages::dataspace(&[3, 10], Some(&[None, Some(10)]));
    let mut want = vec![1, 2, 1, 0, 0, 0, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0, 10, 0, 0, 0, 0, 0, 0, 0];
    want.extend([0xff; 8]);
    want.extend([10, 0, 0, 0, 0, 0, 0, 0]);
    assert_eq!(got, want);
    assert_eq!(
        messages::dataspace(&[1], None),
        [1, 1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0]
    );
    assert_eq!(messages::fill_value(true), [2, 3, 2, 1, 0, 0, 0, 0]);
    assert_eq!(messages::fill_value(false), [2, 2, 2, 1, 0, 0, 0, 0]);
    let chunked = messages::chunked_layout(0x0102, &[4096, 10], 4);
    let mut want = vec![3, 2, 3, 2, 1, 0, 0, 0, 0, 0, 0];
    want.extend([0, 0x10, 0, 0, 10, 0, 0, 0, 4, 0, 0, 0]);
    assert_eq!(chunked, want);
    let contiguous = messages::contiguous_layout(0x40, 0x80);
    assert_eq!(contiguous, [3, 1, 0x40, 0, 0, 0, 0, 0, 0, 0, 0x80, 0, 0, 0, 0, 0, 0, 0]);
}

#[test]
fn filter_pipeline_lists_shuffle_then_deflate() {
    let chunking = Chunking {
        chunk: vec![4096, 10],
        max: vec![None, Some(10)],
        shuffle: true,
        deflate: Some(4),
    };
    let got = messages::filter_pipeline(&chunking, 4).unwrap();
    let mut want = vec![1, 2, 0, 0, 0, 0, 0, 0];
    // id 2, name length 8, flags 1 (optional), 1 value; "shuffle\0"; 4; padding.
    want.extend([2, 0, 8, 0, 1, 0, 1, 0]);
    want.extend(b"shuffle\0");
    want.extend([4, 0, 0, 0, 0, 0, 0, 0]);
    want.extend([1, 0, 8, 0, 1, 0, 1, 0]);
    want.extend(b"deflate\0");
    want.extend([4, 0, 0, 0, 0, 0, 0, 0]);
    assert_eq!(got, want);
    let plain = Chunking {
        shuffle: false,
        deflate: None,
        ..chunking
    };
    assert_eq!(messages::filter_pipeline(&plain, 4), None);
}

#[test]
fn attribute_and_object_header_frame_their_parts() {
    let attribute = Attribute {
        name: "Resolution".into(),
        float: Float::F32,
        values: vec![0.25],
    };
    let got = messages::attribute(&attribute);
    let mut want = vec![1, 0, 11, 0, 20, 0, 16, 0];
    want.extend(b"Resolution\0\0\0\0\0\0");
    want.extend(messages::pad8(messages::datatype(Float::F32)));
    want.extend([1, 1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0]);
    want.extend([0, 0, 0x80, 0x3e]); // 0.25f32 = 0x3e800000
    assert_eq!(got, want);
    // One message of 3 bytes: padded to 8, the header data is 16 bytes.
    let header = messages::object_header(&[(0x0011, vec![7, 8, 9])]);
    let want = [
        1, 0, 1, 0, 1, 0, 0, 0, 16, 0, 0, 0, 0, 0, 0, 0, // prefix
        0x11, 0, 8, 0, 0, 0, 0, 0, 7, 8, 9, 0, 0, 0, 0, 0, // the message
    ];
    assert_eq!(header, want);
}

#[test]
fn local_heap_symbol_node_and_group_btree() {
    let (heap, offsets) = groups::local_heap(0x100, &["Poses", "Spheres"]);
    assert_eq!(offsets, [8, 16]);
    let mut want = b"HEAP\0\0\0\0".to_vec();
    want.extend([24, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0]); // size, no free block
    want.extend([0x20, 1, 0, 0, 0, 0, 0, 0]); // the data right after the 32-byte header
    want.extend(b"\0\0\0\0\0\0\0\0Poses\0\0\0Spheres\0");
    assert_eq!(heap, want);
    let node = groups::symbol_node(&[(8, 0x300), (16, 0x400)]);
    assert_eq!(&node[..8], b"SNOD\x01\x00\x02\x00");
    assert_eq!((u64_at(&node, 8), u64_at(&node, 16)), (8, 0x300));
    assert_eq!((u64_at(&node, 48), u64_at(&node, 56)), (16, 0x400));
    assert_eq!(node.len(), 8 + 8 * 40, "sized for 2 × leaf K entries");
    let tree = groups::group_btree(Some((0x500, 16)));
    assert_eq!(&tree[..8], b"TREE\x00\x00\x01\x00");
    assert_eq!((u64_at(&tree, 8), u64_at(&tree, 16)), (UNDEFINED, UNDEFINED));
    assert_eq!(
        (u64_at(&tree, 24), u64_at(&tree, 32), u64_at(&tree, 40)),
        (0, 0x500, 16)
    );
    assert_eq!(tree.len(), 24 + 32 * 8 + 33 * 8, "sized for 2 × internal K children");
}

#[test]
fn shuffle_groups_bytes_by_significance() {
    let data = [1, 2, 3, 4, 5, 6, 7, 8];
    assert_eq!(chunks::shuffle(&data, 4), [1, 5, 2, 6, 3, 7, 4, 8]);
    assert_eq!(chunks::shuffle(&data, 2), [1, 3, 5, 7, 2, 4, 6, 8]);
}

/// A node's (level, entries, left, right, keys' first offsets, children).
fn parse_node(file: &[u8], at: u64) -> (u8, usize, u64, u64, Vec<u64>, Vec<u64>) {
    let b = &file[at as usize..];
    assert_eq!(&b[..5], b"TREE\x01");
    let n = u16_at(b, 6) as usize;
    let key = 8 + 8 * 3;
    let mut keys = Vec::new();
    let mut children = Vec::new();
    for i in 0..=n {
        let k = 24 + i * (key + 8);
        keys.push(u64_at(b, k + 8));
        if i < n {
            children.push(u64_at(b, k + key));
        }
    }
    (b[5], n, u64_at(b, 8), u64_at(b, 16), keys, children)
}

#[test]
fn chunk_btree_grows_levels_past_2k_children() {
    // 4100 chunks of one row: leaves of 64, then 65 level-1 nodes over them, under a
    // level-2 root of two children (64 + 1).
    let rows = 4100u64;
    let values: Vec<f32> = (0..rows).map(|r| r as f32).collect();
    let mut dataset = Dataset::f32("d", &[rows, 1], &values);
    let chunking = Chunking {
        chunk: vec![1, 1],
        max: vec![None, Some(1)],
        shuffle: false,
        deflate: None,
    };
    dataset.chunking = Some(chunking.clone());
    let mut buf = FileBuf::default();
    let root = chunks::write_chunks(&mut buf, &dataset, &chunking).unwrap();
    let file = buf.0;
    let (level, n, left, right, keys, children) = parse_node(&file, root);
    assert_eq!((level, n, left, right), (2, 2, UNDEFINED, UNDEFINED));
    assert_eq!(keys, [0, 64 * 64, rows]);
    let (level, n, _, right, keys, mids) = parse_node(&file, children[0]);
    assert_eq!(
        (level, n, right),
        (1, 2 * CHUNK_K, children[0] + chunks::node_size(3) as u64)
    );
    assert_eq!((keys[0], keys[1], keys[64]), (0, 64, 64 * 64));
    let (level, n, left, _, keys, chunk_addresses) = parse_node(&file, mids[1]);
    assert_eq!((level, n, left), (0, 64, mids[0]));
    assert_eq!(keys[0], 64);
    // Chunk 64 holds row 64's value.
    let at = chunk_addresses[0] as usize;
    assert_eq!(f32::from_le_bytes(file[at..at + 4].try_into().unwrap()), 64.0);
    let (_, n, _, _, keys, _) = parse_node(&file, children[1]);
    assert_eq!((n, keys.clone()), (1, vec![4096, rows]));
}

#[test]
fn chunks_are_padded_shuffled_and_deflated() {
    // 3 rows in chunks of 2: the second chunk's missing row is zeros.
    let values: Vec<f32> = (1..=6).map(|v| v as f32).collect();
    let mut dataset = Dataset::f32("d", &[3, 2], &values);
    let chunking = Chunking {
        chunk: vec![2, 2],
        max: vec![None, Some(2)],
        shuffle: true,
        deflate: Some(4),
    };
    dataset.chunking = Some(chunking.clone());
    let mut buf = FileBuf::default();
    let root = chunks::write_chunks(&mut buf, &dataset, &chunking).unwrap();
    let (_, n, _, _, keys, children) = parse_node(&buf.0, root);
    assert_eq!((n, keys), (2, vec![0, 2, 4]));
    let stored = u32::from_le_bytes(buf.0[root as usize + 24 + 40..][..4].try_into().unwrap());
    let at = children[1] as usize;
    let inflated = miniz_oxide::inflate::decompress_to_vec_zlib(&buf.0[at..at + stored as usize]).unwrap();
    let plain: Vec<u8> = [5f32, 6.0, 0.0, 0.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    assert_eq!(inflated, chunks::shuffle(&plain, 4));
    // An empty dataset allocates no chunk and no tree.
    let empty = Dataset {
        shape: vec![0, 2],
        data: Vec::new(),
        ..dataset
    };
    assert_eq!(
        chunks::write_chunks(&mut FileBuf::default(), &empty, &chunking).unwrap(),
        UNDEFINED
    );
}

#[test]
fn encode_ends_at_the_superblocks_end_of_file_and_refuses_bad_input() {
    let group = Group {
        name: "G".into(),
        datasets: vec![Dataset::f64("d", &[2], &[1.0, 2.0])],
    };
    let file = encode(std::slice::from_ref(&group)).unwrap();
    assert_eq!(&file[..8], groups::SIGNATURE);
    assert_eq!(u64_at(&file, 40), file.len() as u64);
    let root_header = u64_at(&file, 64);
    assert_eq!(&file[root_header as usize..root_header as usize + 4], [1, 0, 1, 0]);
    let short = Group {
        datasets: vec![Dataset::f64("d", &[3], &[1.0, 2.0])],
        ..group.clone()
    };
    assert!(matches!(encode(&[short]), Err(Hdf5Error::DataSize { bytes: 16, .. })));
    let bad = Group {
        name: "a/b".into(),
        ..group.clone()
    };
    assert!(matches!(encode(&[bad]), Err(Hdf5Error::Name(_))));
    let crowded = vec![group; 9];
    assert!(matches!(
        encode(&crowded),
        Err(Hdf5Error::TooManyMembers { count: 9, .. })
    ));
}
