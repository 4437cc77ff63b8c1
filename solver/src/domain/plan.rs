//! [`Plan`]: what one domain of a partition holds and trades, built from the
//! global mesh and the partition alone, so every rank computes its own and
//! its peers agree with it without talking.

use crate::mesh::Mesh;
use crate::partition::Partition;

/// A source of a halo node's force that lives on another domain: bit 31 set,
/// the rest an index into the flat receive buffer (in triplets).
pub(crate) const REMOTE: u32 = 1 << 31;

/// One domain's share of a partitioned mesh: its elements and nodes (local
/// index to global, both ascending), which nodes it owns, and the force slots
/// it trades with its peers every step.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// This domain's index (the MPI rank).
    pub rank: usize,
    /// Domains in all.
    pub size: usize,
    /// Global index of each local element, ascending.
    pub elements: Vec<u32>,
    /// Global index of each local node, ascending: every node of a local element.
    pub nodes: Vec<u32>,
    /// Whether this domain owns each local node: the lowest domain whose
    /// elements touch it. A node's kinetic energy and prescribed work count
    /// on its owner alone; every domain touching it updates it (the same bits
    /// everywhere, since its force is summed in the same global order).
    pub owned: Vec<bool>,
    /// The domains this one shares nodes with, ascending.
    pub peers: Vec<u32>,
    /// Per peer, the local force slots (`8 * local element + corner`) sent
    /// to it, ordered by (global node, global element, corner).
    pub send_slots: Vec<Vec<u32>>,
    /// Per peer, how many slots come back from it, in the same order.
    pub recv_counts: Vec<usize>,
    /// Local nodes touched by other domains' elements too.
    pub halo_nodes: Vec<u32>,
    /// `halo_sources[halo_offsets[i]..halo_offsets[i + 1]]`: halo node `i`'s
    /// force slots in global slot order (`8 * global element + corner`, as a
    /// one-domain run sums them): a local slot, or `REMOTE | triplet index`
    /// into the received slots (peers in order, each peer's in its order).
    pub halo_offsets: Vec<u32>,
    /// See `halo_offsets`.
    pub halo_sources: Vec<u32>,
    /// `send_slots` as they are without patches: the hexahedron slots. The
    /// slots sent never change, only where their forces are kept.
    hex_send_slots: Vec<Vec<u32>>,
    /// Per entry of `halo_sources` (in the order it has without patches): the
    /// global slot `8 * global element + corner` and the source without
    /// patches (a local hexahedron slot, or remote).
    hex_sources: Vec<(u32, u32)>,
}

impl Plan {
    /// Domain `rank`'s plan of `mesh` split by `partition`.
    pub fn new(mesh: &Mesh, partition: &Partition, rank: usize) -> Plan {
        let size = partition.parts;
        let me = rank as u32;
        let part = &partition.part;
        // Per node: the domains whose elements touch it, sorted.
        let mut touching: Vec<Vec<u32>> = vec![Vec::new(); mesh.nodes.len()];
        for (e, conn) in mesh.elements.iter().enumerate() {
            for &n in conn {
                let t = &mut touching[n as usize];
                if let Err(at) = t.binary_search(&part[e]) {
                    t.insert(at, part[e]);
                }
            }
        }
        let elements: Vec<u32> = (0..mesh.elements.len() as u32).filter(|&e| part[e as usize] == me).collect();
        let nodes: Vec<u32> = (0..mesh.nodes.len() as u32).filter(|&n| touching[n as usize].contains(&me)).collect();
        let mut local_node = vec![u32::MAX; mesh.nodes.len()];
        for (i, &n) in nodes.iter().enumerate() {
            local_node[n as usize] = i as u32;
        }
        let mut local_element = vec![u32::MAX; mesh.elements.len()];
        for (i, &e) in elements.iter().enumerate() {
            local_element[e as usize] = i as u32;
        }
        let owned = nodes.iter().map(|&n| touching[n as usize][0] == me).collect();
        let mut peers: Vec<u32> =
            nodes.iter().flat_map(|&n| touching[n as usize].iter().copied()).filter(|&d| d != me).collect();
        peers.sort_unstable();
        peers.dedup();
        let peer_index = |d: u32| peers.binary_search(&d).ok();

        // Every slot (node, element, corner) at a node two or more domains touch,
        // by the domain that computes it: sent to every other domain at the node.
        let mut send: Vec<Vec<(u32, u32, u8)>> = vec![Vec::new(); peers.len()];
        let mut recv: Vec<Vec<(u32, u32, u8)>> = vec![Vec::new(); peers.len()];
        for (e, conn) in mesh.elements.iter().enumerate() {
            for (a, &n) in conn.iter().enumerate() {
                let t = &touching[n as usize];
                if t.len() < 2 || !t.contains(&me) {
                    continue;
                }
                let slot = (n, e as u32, a as u8);
                if part[e] == me {
                    for &d in t.iter().filter(|&&d| d != me) {
                        send[peer_index(d).expect("a peer touches the node")].push(slot);
                    }
                } else {
                    recv[peer_index(part[e]).expect("a peer computes the slot")].push(slot);
                }
            }
        }
        for list in send.iter_mut().chain(recv.iter_mut()) {
            list.sort_unstable();
        }
        let send_slots: Vec<Vec<u32>> = send
            .iter()
            .map(|l| l.iter().map(|&(_, e, a)| 8 * local_element[e as usize] + a as u32).collect())
            .collect();
        let recv_counts = recv.iter().map(Vec::len).collect();

        // Each halo node's sources in global slot order.
        let mut sources: Vec<(u32, u32, u8, u32)> = Vec::new();
        let mut flat = 0u32;
        for list in &recv {
            for &(n, e, a) in list {
                sources.push((n, e, a, REMOTE | flat));
                flat += 1;
            }
        }
        for &e in &elements {
            for (a, &n) in mesh.elements[e as usize].iter().enumerate() {
                if touching[n as usize].len() > 1 {
                    sources.push((n, e, a as u8, 8 * local_element[e as usize] + a as u32));
                }
            }
        }
        sources.sort_unstable();
        let (mut halo_nodes, mut halo_offsets, mut halo_sources) = (Vec::new(), vec![0u32], Vec::new());
        for (i, s) in sources.iter().enumerate() {
            if i == 0 || sources[i - 1].0 != s.0 {
                if i > 0 {
                    halo_offsets.push(halo_sources.len() as u32);
                }
                halo_nodes.push(local_node[s.0 as usize]);
            }
            halo_sources.push(s.3);
        }
        let hex_sources = sources.iter().map(|&(_, e, a, src)| (8 * e + a as u32, src)).collect();
        if !sources.is_empty() {
            halo_offsets.push(halo_sources.len() as u32);
        }
        let hex_send_slots = send_slots.clone();
        Plan {
            rank,
            size,
            elements,
            nodes,
            owned,
            peers,
            send_slots,
            recv_counts,
            halo_nodes,
            halo_offsets,
            halo_sources,
            hex_send_slots,
            hex_sources,
        }
    }

    /// Sets the slots after enrichment changed which elements are patches:
    /// `global_patch` is every global element's patch index in the run (the
    /// same on every domain, `NO_PATCH` for a hexahedron), `local_patch` every
    /// local element's index among this domain's patches, `slots` a patch's
    /// force slots. A patched element's corner `a` sends its patch's slot `a`
    /// (`8 * local elements + local patch * slots + a`), and each halo node sums
    /// its slots as a one-domain run does: the hexahedra's by (element, corner),
    /// then the patches' by (patch, corner).
    pub(crate) fn rekey(&mut self, global_patch: &[u32], local_patch: &[u32], slots: usize) {
        let ne = self.elements.len() as u32;
        let local_slot = |hex_slot: u32| match local_patch[(hex_slot / 8) as usize] {
            crate::simulation::NO_PATCH => hex_slot,
            p => 8 * ne + p * slots as u32 + hex_slot % 8,
        };
        for (sent, hex) in self.send_slots.iter_mut().zip(&self.hex_send_slots) {
            for (s, &h) in sent.iter_mut().zip(hex) {
                *s = local_slot(h);
            }
        }
        let mut keyed: Vec<(u64, u32)> = Vec::with_capacity(8);
        for i in 0..self.halo_nodes.len() {
            let range = self.halo_offsets[i] as usize..self.halo_offsets[i + 1] as usize;
            keyed.clear();
            keyed.extend(self.hex_sources[range.clone()].iter().map(|&(g, src)| {
                let src = if src & REMOTE != 0 { src } else { local_slot(src) };
                match global_patch[(g / 8) as usize] {
                    crate::simulation::NO_PATCH => (g as u64, src),
                    p => ((1u64 << 40) + 8 * p as u64 + (g % 8) as u64, src),
                }
            }));
            keyed.sort_unstable();
            for (s, &(_, src)) in self.halo_sources[range].iter_mut().zip(&keyed) {
                *s = src;
            }
        }
    }

    /// Slots received per step from all peers together.
    pub fn received(&self) -> usize {
        self.recv_counts.iter().sum()
    }
}
