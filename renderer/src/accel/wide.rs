//! A 4-wide BVH collapsed from the binary one (Wald et al. 2008, "Getting rid of packets";
//! Dammertz et al. 2008, "Shallow bounding volume hierarchies"): each node holds its up to
//! four children's boxes as structure-of-arrays lanes, so one ray tests all four at once.

use glam::Vec4;

use crate::accel::bvh::{Bvh, RayBox};

/// Child slot states in [`Node4::count`].
const EMPTY: u32 = u32::MAX;
const INNER: u32 = 0;

#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct Node4 {
    /// The children's box planes, lane by lane: min x, y, z, then max x, y, z.
    pub planes: [Vec4; 6],
    /// Inner child: its node index; leaf child: its first primitive reference.
    pub index: [u32; 4],
    /// `INNER`, `EMPTY`, or the leaf's primitive count.
    pub count: [u32; 4],
}

#[derive(Clone, Debug, Default)]
pub struct Bvh4 {
    pub nodes: Vec<Node4>,
    pub refs: Vec<u32>,
    /// The whole tree is one leaf (at most a handful of primitives): `refs[..root_leaf]`.
    root_leaf: u32,
}

impl Bvh4 {
    pub fn from_binary(b: &Bvh) -> Bvh4 {
        if b.nodes.is_empty() {
            return Bvh4::default();
        }
        if b.nodes[0].count > 0 {
            return Bvh4 { nodes: Vec::new(), refs: b.refs.clone(), root_leaf: b.nodes[0].count };
        }
        let mut out = Bvh4 { nodes: Vec::with_capacity(b.nodes.len() / 2), refs: b.refs.clone(), root_leaf: 0 };
        out.collapse(b, 0);
        out
    }

    /// Appends the wide node for binary interior node `i`; returns its index.
    fn collapse(&mut self, b: &Bvh, i: usize) -> u32 {
        // Open the largest inner child until there are four.
        let mut kids = vec![i + 1, b.nodes[i].index as usize];
        while kids.len() < 4 {
            let area = |k: usize| {
                let n = &b.nodes[k];
                let e = n.max - n.min;
                e.x * e.y + e.y * e.z + e.z * e.x
            };
            let best = kids
                .iter()
                .enumerate()
                .filter(|(_, k)| b.nodes[**k].count == 0)
                .max_by(|a, c| area(*a.1).total_cmp(&area(*c.1)));
            let Some((slot, &k)) = best else { break };
            kids.swap_remove(slot);
            kids.push(k + 1);
            kids.push(b.nodes[k].index as usize);
        }
        let me = self.nodes.len();
        let inf = Vec4::splat(f32::INFINITY);
        self.nodes.push(Node4 { planes: [inf, inf, inf, -inf, -inf, -inf], index: [0; 4], count: [EMPTY; 4] });
        for (slot, &k) in kids.iter().enumerate() {
            let n = b.nodes[k];
            let (index, count) = if n.count > 0 { (n.index, n.count) } else { (self.collapse(b, k), INNER) };
            let node = &mut self.nodes[me];
            for a in 0..3 {
                node.planes[a][slot] = n.min[a];
                node.planes[a + 3][slot] = n.max[a];
            }
            node.index[slot] = index;
            node.count[slot] = count;
        }
        me as u32
    }

    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node4>() + self.refs.len() * 4
    }

    /// How many of `refs` the root leaf holds when the tree is that one leaf (no nodes).
    pub fn root_leaf(&self) -> u32 {
        self.root_leaf
    }

    /// The tree from its parts (as read back from a file), checked so that no traversal can
    /// index out of range or loop: every inner child comes after its parent, every leaf lies
    /// within `refs`. The references themselves are the caller's to check.
    pub fn from_parts(nodes: Vec<Node4>, refs: Vec<u32>, root_leaf: u32) -> Result<Bvh4, String> {
        if (nodes.is_empty() && root_leaf as usize > refs.len()) || (!nodes.is_empty() && root_leaf != 0) {
            return Err(format!("a root leaf of {root_leaf} references with {} nodes", nodes.len()));
        }
        for (i, n) in nodes.iter().enumerate() {
            for slot in 0..4 {
                let (index, count) = (n.index[slot] as usize, n.count[slot]);
                let ok = match count {
                    EMPTY => true,
                    INNER => index > i && index < nodes.len(),
                    c => index.checked_add(c as usize).is_some_and(|end| end <= refs.len()),
                };
                if !ok {
                    return Err(format!("node {i} child {slot} (index {index}, count {count}) is out of range"));
                }
            }
        }
        Ok(Bvh4 { nodes, refs, root_leaf })
    }

    /// Visits the leaves a ray may reach, nearest box first; `visit` as in
    /// [`Bvh::traverse`].
    #[inline]
    pub fn traverse(&self, ray: &RayBox, mut t_max: f32, mut visit: impl FnMut(&[u32], f32) -> Option<f32>) {
        if self.nodes.is_empty() {
            if self.root_leaf > 0 {
                let _ = visit(&self.refs[..self.root_leaf as usize], t_max);
            }
            return;
        }
        let (ox, oy, oz) = (Vec4::splat(ray.origin_lo.x), Vec4::splat(ray.origin_lo.y), Vec4::splat(ray.origin_lo.z));
        let (hx, hy, hz) = (Vec4::splat(ray.origin_hi.x), Vec4::splat(ray.origin_hi.y), Vec4::splat(ray.origin_hi.z));
        let (ix, iy, iz) = (Vec4::splat(ray.inv_dir.x), Vec4::splat(ray.inv_dir.y), Vec4::splat(ray.inv_dir.z));
        let t_min = Vec4::splat(ray.t_min);
        let mut stack = Stack::new((0, INNER, 0.0));
        while let Some((index, count, t_enter)) = stack.pop() {
            if t_enter > t_max {
                continue;
            }
            if count != INNER {
                let s = index as usize;
                match visit(&self.refs[s..s + count as usize], t_max) {
                    Some(t) => t_max = t,
                    None => return,
                }
                continue;
            }
            let n = &self.nodes[index as usize];
            crate::stats::count(crate::stats::Event::BvhNode);
            let p = &n.planes;
            let (ax, bx) = ((p[0] - ox) * ix, (p[3] - hx) * ix);
            let (ay, by) = ((p[1] - oy) * iy, (p[4] - hy) * iy);
            let (az, bz) = ((p[2] - oz) * iz, (p[5] - hz) * iz);
            let near = ax.min(bx).max(ay.min(by)).max(az.min(bz)).max(t_min);
            let far = ax.max(bx).min(ay.max(by)).min(az.max(bz)).min(Vec4::splat(t_max))
                * Vec4::splat(crate::accel::bvh::SLAB_ROBUST);
            let mut mask = near.cmple(far).bitmask();
            for slot in 0..4 {
                // (An empty slot's box, +inf to -inf, becomes everything once min / max swap
                // its planes.)
                if n.count[slot] == EMPTY {
                    mask &= !(1 << slot);
                }
            }
            // Push the hit children far to near so the nearest is popped first.
            let child = |slot: u32| (n.index[slot as usize], n.count[slot as usize], near[slot as usize]);
            match mask.count_ones() {
                0 => {}
                1 => stack.push(child(mask.trailing_zeros())),
                2 => {
                    let (a, b) = (child(mask.trailing_zeros()), child(31 - mask.leading_zeros()));
                    let (first, second) = if a.2 < b.2 { (a, b) } else { (b, a) };
                    stack.push(second);
                    stack.push(first);
                }
                k => {
                    let mut order = [(0, 0, 0f32); 4];
                    let mut bits = mask;
                    for o in order.iter_mut() {
                        if bits != 0 {
                            *o = child(bits.trailing_zeros());
                            bits &= bits - 1;
                        }
                    }
                    let order = &mut order[..k as usize];
                    // Insertion sort, farthest first: at most four entries.
                    for i in 1..order.len() {
                        let mut j = i;
                        while j > 0 && order[j - 1].2 < order[j].2 {
                            order.swap(j - 1, j);
                            j -= 1;
                        }
                    }
                    for &e in order.iter() {
                        stack.push(e);
                    }
                }
            }
        }
    }
}

/// A traversal stack of (node or leaf, count, entry distance). Short, because it is cleared
/// for every ray (96 entries cost 84 instructions a ray, 5 % of a camera ray on the OCC knob);
/// entries beyond it (deep trees: SAH peeling one primitive at a time off exponentially spaced
/// ones) go on top of it, to the heap.
struct Stack {
    entries: [(u32, u32, f32); 32],
    len: usize,
    spill: Vec<(u32, u32, f32)>,
}

impl Stack {
    #[inline(always)]
    fn new(first: (u32, u32, f32)) -> Self {
        let mut entries = [(0, 0, 0.0); 32];
        entries[0] = first;
        Self { entries, len: 1, spill: Vec::new() }
    }

    #[inline(always)]
    fn push(&mut self, e: (u32, u32, f32)) {
        if self.len < self.entries.len() && self.spill.is_empty() {
            self.entries[self.len] = e;
            self.len += 1;
        } else {
            self.spill.push(e);
        }
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<(u32, u32, f32)> {
        if let Some(e) = self.spill.pop() {
            return Some(e);
        }
        self.len = self.len.checked_sub(1)?;
        Some(self.entries[self.len])
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::accel::bvh::{BuildPrim, Bvh, BvhSettings, RayBox};
    use crate::math::{Aabb, Ray};

    #[test]
    fn a_tree_deeper_than_the_stack_loses_no_node() {
        // Boxes growing geometrically along x: the SAH peels one off at a time, a tree far
        // deeper than the traversal stacks' arrays; a ray along x crosses them all.
        const N: i32 = 120;
        let prims: Vec<BuildPrim> = (0..N)
            .map(|k| {
                let x = 20f64.powi(k);
                let bounds = Aabb::from_points([DVec3::new(x, 0.0, 0.0), DVec3::new(x * 1.1, 1.0, 1.0)]);
                BuildPrim { bounds, centroid: bounds.center(), id: k as u32 }
            })
            .collect();
        let binary = Bvh::build(prims, &BvhSettings { max_leaf: 1, ..Default::default() });
        assert!(binary.depth() > 100, "depth {}", binary.depth());
        let wide = Bvh4::from_binary(&binary);
        let ray = RayBox::new(&Ray::new(DVec3::new(0.0, 0.5, 0.5), DVec3::X));
        for seen in [
            {
                let mut v = Vec::new();
                binary.traverse(&ray, f32::INFINITY, |refs, t| {
                    v.extend_from_slice(refs);
                    Some(t)
                });
                v
            },
            {
                let mut v = Vec::new();
                wide.traverse(&ray, f32::INFINITY, |refs, t| {
                    v.extend_from_slice(refs);
                    Some(t)
                });
                v
            },
        ] {
            let mut seen = seen;
            seen.sort_unstable();
            seen.dedup();
            assert_eq!(seen.len(), N as usize, "visited {} of {N} boxes", seen.len());
        }
    }
}
