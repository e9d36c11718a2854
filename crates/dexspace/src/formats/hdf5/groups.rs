//! The superblock and the structures of a symbol-table group (specification sections
//! II, III.A.1, III.B and III.C): its local heap of names, one symbol table node of
//! entries, and the group B-tree pointing at that node.

use super::{FileBuf, Hdf5Error, UNDEFINED, messages};

/// The format signature that starts every HDF5 file.
pub(super) const SIGNATURE: &[u8; 8] = b"\x89HDF\r\n\x1a\n";
/// Size of the version 0 superblock with 8-byte offsets and lengths (bytes): 24 bytes
/// of versions, sizes, K values and flags, 4 addresses, the root's symbol table entry.
pub(super) const SUPERBLOCK_SIZE: usize = 24 + 4 * 8 + ENTRY_SIZE;
/// Group leaf node K: a symbol table node holds up to 2K entries (HDF5's default, 4).
pub(super) const GROUP_LEAF_K: u16 = 4;
/// Group internal node K: a group B-tree node holds up to 2K children (default 16).
pub(super) const GROUP_INTERNAL_K: u16 = 16;
/// Size of a symbol table entry (bytes): name offset, header address, cache type,
/// reserved, and a 16-byte scratch pad.
const ENTRY_SIZE: usize = 8 + 8 + 4 + 4 + 16;
/// The local heap's "no free block" offset: the HDF5 library writes and expects 1
/// there (never a valid offset, since heap blocks are 8-byte aligned), not the
/// undefined address the specification's text names.
const HEAP_NO_FREE_BLOCK: u64 = 1;
/// Cache type of a symbol table entry whose scratch pad holds the group's B-tree and
/// heap addresses (the root group's, in the superblock).
const CACHE_SYMBOL_TABLE: u32 = 1;

/// The addresses of a written group.
pub(super) struct GroupTables {
    /// The group's object header.
    pub header: u64,
    /// Its B-tree.
    pub btree: u64,
    /// Its local heap.
    pub heap: u64,
}

/// The version 0 superblock (II.A), with the root group's entry caching its tables.
pub(super) fn superblock(end_of_file: u64, root: &GroupTables) -> Vec<u8> {
    let mut out = SIGNATURE.to_vec();
    // Superblock, free-space, root entry, reserved, shared header versions; the sizes
    // of offsets and lengths; reserved.
    out.extend_from_slice(&[0, 0, 0, 0, 0, 8, 8, 0]);
    out.extend_from_slice(&GROUP_LEAF_K.to_le_bytes());
    out.extend_from_slice(&GROUP_INTERNAL_K.to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes()); // file consistency flags
    for address in [0, UNDEFINED, end_of_file, UNDEFINED] {
        // base address, free-space info, end of file, driver information
        out.extend_from_slice(&u64::to_le_bytes(address));
    }
    out.extend_from_slice(&entry(0, root.header, Some((root.btree, root.heap))));
    out
}

/// A symbol table entry (III.C): the name's heap offset, the object header's address,
/// and for a cached group its B-tree and heap addresses.
fn entry(name_offset: u64, header: u64, cached: Option<(u64, u64)>) -> Vec<u8> {
    let mut out = name_offset.to_le_bytes().to_vec();
    out.extend_from_slice(&header.to_le_bytes());
    out.extend_from_slice(&(if cached.is_some() { CACHE_SYMBOL_TABLE } else { 0 }).to_le_bytes());
    out.extend_from_slice(&[0; 4]);
    let (btree, heap) = cached.unwrap_or((0, 0));
    out.extend_from_slice(&btree.to_le_bytes());
    out.extend_from_slice(&heap.to_le_bytes());
    out
}

/// A local heap (III.D) holding `names`, at `address`: the header ("HEAP", version 0,
/// the data segment's size, the free list's head and the segment's address) and the
/// segment, which starts with the empty string; each name is NUL-terminated and padded
/// to 8 bytes. Returns the bytes and each name's offset.
pub(super) fn local_heap(address: u64, names: &[&str]) -> (Vec<u8>, Vec<u64>) {
    let mut data = vec![0u8; 8];
    let mut offsets = Vec::with_capacity(names.len());
    for name in names {
        offsets.push(data.len() as u64);
        data.extend_from_slice(name.as_bytes());
        data.push(0);
        data.resize(data.len().next_multiple_of(8), 0);
    }
    let mut out = b"HEAP".to_vec();
    out.extend_from_slice(&[0, 0, 0, 0]);
    out.extend_from_slice(&(data.len() as u64).to_le_bytes());
    out.extend_from_slice(&HEAP_NO_FREE_BLOCK.to_le_bytes());
    out.extend_from_slice(&(address + 32).to_le_bytes());
    out.extend_from_slice(&data);
    (out, offsets)
}

/// A symbol table node (III.B): "SNOD", version 1, a reserved byte, the entry count
/// and the entries, sorted by name, in a node sized for 2K entries (readers read it
/// whole).
pub(super) fn symbol_node(entries: &[(u64, u64)]) -> Vec<u8> {
    let mut out = b"SNOD".to_vec();
    out.extend_from_slice(&[1, 0]);
    out.extend_from_slice(&(entries.len() as u16).to_le_bytes());
    for &(name_offset, header) in entries {
        out.extend_from_slice(&entry(name_offset, header, None));
    }
    out.resize(8 + 2 * GROUP_LEAF_K as usize * ENTRY_SIZE, 0);
    out
}

/// A group B-tree leaf (III.A.1, node type 0) over one symbol table node, or none: the
/// keys are heap offsets of names, key 0 the empty string and key 1 the node's last
/// name. Sized for 2K children like every node of the tree.
pub(super) fn group_btree(node: Option<(u64, u64)>) -> Vec<u8> {
    let mut out = b"TREE".to_vec();
    out.extend_from_slice(&[0, 0]); // node type 0 (group), level 0 (leaf)
    out.extend_from_slice(&u16::from(node.is_some()).to_le_bytes());
    out.extend_from_slice(&UNDEFINED.to_le_bytes()); // left sibling
    out.extend_from_slice(&UNDEFINED.to_le_bytes()); // right sibling
    out.extend_from_slice(&0u64.to_le_bytes()); // key 0: the empty string
    if let Some((address, last_name)) = node {
        out.extend_from_slice(&address.to_le_bytes());
        out.extend_from_slice(&last_name.to_le_bytes());
    }
    let two_k = 2 * GROUP_INTERNAL_K as usize;
    out.resize(24 + two_k * 8 + (two_k + 1) * 8, 0);
    out
}

/// Writes a group of `members` (name, object header address): its heap, node, B-tree
/// and object header (one symbol table message). `name` names it in errors.
pub(super) fn write_group(
    buf: &mut FileBuf,
    name: &str,
    mut members: Vec<(&str, u64)>,
) -> Result<GroupTables, Hdf5Error> {
    let max = 2 * GROUP_LEAF_K as usize;
    if members.len() > max {
        return Err(Hdf5Error::TooManyMembers {
            name: name.to_string(),
            count: members.len(),
            max,
        });
    }
    // Readers search the node by binary search on the names' bytes.
    members.sort_by(|a, b| a.0.as_bytes().cmp(b.0.as_bytes()));
    let names: Vec<&str> = members.iter().map(|m| m.0).collect();
    let (heap_bytes, offsets) = local_heap(buf.next(), &names);
    let heap = buf.put(&heap_bytes);
    let node = match offsets.last() {
        None => None,
        Some(&last) => {
            let entries: Vec<(u64, u64)> = offsets.iter().zip(&members).map(|(&o, m)| (o, m.1)).collect();
            Some((buf.put(&symbol_node(&entries)), last))
        }
    };
    let btree = buf.put(&group_btree(node));
    let message = messages::symbol_table(btree, heap);
    let header = buf.put(&messages::object_header(&[(messages::SYMBOL_TABLE, message)]));
    Ok(GroupTables { header, btree, heap })
}
