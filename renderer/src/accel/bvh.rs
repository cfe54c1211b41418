//! A bounding volume hierarchy over primitive references: binned SAH build (Wald 2007,
//! "On fast construction of SAH-based bounding volume hierarchies"), parallel with rayon,
//! flattened into 32-byte nodes in depth-first order, traversed front to back.

use glam::Vec3;

use crate::math::Aabb;

/// A flattened node. Interior: `count == 0`, the left child follows the node, the right child
/// is at `index`. Leaf: primitives `refs[index..index + count]`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Node {
    pub min: Vec3,
    pub index: u32,
    pub max: Vec3,
    pub count: u32,
}

/// Build parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BvhSettings {
    pub max_leaf: usize,
    /// Cost of a primitive test relative to a node visit.
    pub prim_cost: f64,
    pub bins: usize,
}

impl Default for BvhSettings {
    fn default() -> Self {
        Self { max_leaf: 4, prim_cost: 2.0, bins: 16 }
    }
}

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    pub nodes: Vec<Node>,
    pub refs: Vec<u32>,
}

/// A primitive for the build: its bounds and the reference stored in the leaves.
#[derive(Clone, Copy, Debug)]
pub struct BuildPrim {
    pub bounds: Aabb,
    pub centroid: glam::DVec3,
    pub id: u32,
}

enum Tree {
    Leaf { bounds: Aabb, ids: Vec<u32> },
    Inner { bounds: Aabb, kids: Box<(Tree, Tree)>, size: usize },
}

impl Tree {
    fn size(&self) -> usize {
        match self {
            Tree::Leaf { .. } => 1,
            Tree::Inner { size, .. } => *size,
        }
    }
}

const PARALLEL_THRESHOLD: usize = 4096;

fn build_rec(prims: &mut [BuildPrim], s: &BvhSettings) -> Tree {
    let bounds = prims.iter().fold(Aabb::EMPTY, |b, p| b.union(p.bounds));
    let leaf = |prims: &mut [BuildPrim]| Tree::Leaf { bounds, ids: prims.iter().map(|p| p.id).collect() };
    if prims.len() <= 1 {
        return leaf(prims);
    }
    let cb = prims.iter().fold(Aabb::EMPTY, |b, p| b.grow(p.centroid));
    let ext = cb.extent();
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let n = prims.len();
    let split = if ext[axis] <= 0.0 {
        if n <= s.max_leaf {
            return leaf(prims);
        }
        n / 2 // all centroids coincide: split the list in the middle
    } else {
        // Binned SAH along the widest centroid axis.
        let nb = s.bins;
        let k = nb as f64 / ext[axis];
        let bin_of = |p: &BuildPrim| (((p.centroid[axis] - cb.min[axis]) * k) as usize).min(nb - 1);
        let mut bb = vec![Aabb::EMPTY; nb];
        let mut bc = vec![0usize; nb];
        for p in prims.iter() {
            let b = bin_of(p);
            bb[b] = bb[b].union(p.bounds);
            bc[b] += 1;
        }
        let mut right_area = vec![0.0; nb];
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0usize);
        let mut right_cnt = vec![0usize; nb];
        for i in (1..nb).rev() {
            acc = acc.union(bb[i]);
            cnt += bc[i];
            right_area[i] = acc.surface_area();
            right_cnt[i] = cnt;
        }
        let (mut best, mut best_cost) = (0, f64::INFINITY);
        let (mut acc, mut cnt) = (Aabb::EMPTY, 0usize);
        for i in 0..nb - 1 {
            acc = acc.union(bb[i]);
            cnt += bc[i];
            let cost = acc.surface_area() * cnt as f64 + right_area[i + 1] * right_cnt[i + 1] as f64;
            if cost < best_cost && cnt > 0 && right_cnt[i + 1] > 0 {
                best_cost = cost;
                best = i + 1;
            }
        }
        let area = bounds.surface_area().max(f64::MIN_POSITIVE);
        let split_cost = 1.0 + s.prim_cost * best_cost / area;
        let leaf_cost = s.prim_cost * n as f64;
        if best == 0 || (n <= s.max_leaf && leaf_cost <= split_cost) {
            if n <= s.max_leaf {
                return leaf(prims);
            }
            n / 2
        } else {
            let mut i = 0;
            for j in 0..n {
                if bin_of(&prims[j]) < best {
                    prims.swap(i, j);
                    i += 1;
                }
            }
            i
        }
    };
    let split = if split == 0 || split == n { n / 2 } else { split };
    if split == n / 2 && ext[axis] > 0.0 {
        // Median fallback: order by centroid so both halves stay spatially coherent.
        prims.select_nth_unstable_by(split, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
    }
    let (l, r) = prims.split_at_mut(split);
    let (a, b) = if n > PARALLEL_THRESHOLD {
        rayon::join(|| build_rec(l, s), || build_rec(r, s))
    } else {
        (build_rec(l, s), build_rec(r, s))
    };
    let size = 1 + a.size() + b.size();
    Tree::Inner { bounds, kids: Box::new((a, b)), size }
}

fn flatten(t: Tree, nodes: &mut Vec<Node>, refs: &mut Vec<u32>) {
    let (bounds, me) = (
        match &t {
            Tree::Leaf { bounds, .. } | Tree::Inner { bounds, .. } => *bounds,
        },
        nodes.len(),
    );
    let (min, max) = bounds.to_f32_conservative();
    nodes.push(Node { min, index: 0, max, count: 0 });
    match t {
        Tree::Leaf { ids, .. } => {
            nodes[me].index = refs.len() as u32;
            nodes[me].count = ids.len() as u32;
            refs.extend(ids);
        }
        Tree::Inner { kids, .. } => {
            let (a, b) = *kids;
            flatten(a, nodes, refs);
            nodes[me].index = nodes.len() as u32;
            flatten(b, nodes, refs);
        }
    }
}

impl Bvh {
    pub fn build(mut prims: Vec<BuildPrim>, settings: &BvhSettings) -> Bvh {
        if prims.is_empty() {
            return Bvh::default();
        }
        let tree = build_rec(&mut prims, settings);
        let mut nodes = Vec::with_capacity(tree.size());
        let mut refs = Vec::with_capacity(prims.len());
        flatten(tree, &mut nodes, &mut refs);
        Bvh { nodes, refs }
    }

    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>() + self.refs.len() * 4
    }

    pub fn depth(&self) -> usize {
        fn rec(b: &Bvh, i: usize) -> usize {
            let n = &b.nodes[i];
            if n.count > 0 { 1 } else { 1 + rec(b, i + 1).max(rec(b, n.index as usize)) }
        }
        if self.nodes.is_empty() { 0 } else { rec(self, 0) }
    }

    /// Visits the leaves a ray may reach, nearest box first. `visit(refs, t_max)` tests a
    /// leaf's primitives and returns the new `t_max` (smaller after a hit), or `None` to stop
    /// (a shadow ray's early exit).
    #[inline]
    pub fn traverse(&self, ray: &RayBox, mut t_max: f32, mut visit: impl FnMut(&[u32], f32) -> Option<f32>) {
        if self.nodes.is_empty() || ray.slab(&self.nodes[0], t_max).is_none() {
            return;
        }
        // Far children with their entry distances, so a pop needs no second box test.
        let mut stack = [(0u32, 0f32); 64];
        // Entries beyond the array (a tree deeper than 64), on top of it.
        let mut spill: Vec<(u32, f32)> = Vec::new();
        let mut sp = 0usize;
        let mut i = 0usize;
        loop {
            let n = &self.nodes[i];
            if n.count > 0 {
                let s = n.index as usize;
                match visit(&self.refs[s..s + n.count as usize], t_max) {
                    Some(t) => t_max = t,
                    None => return,
                }
            } else {
                let (l, r) = (i + 1, n.index as usize);
                match (ray.slab(&self.nodes[l], t_max), ray.slab(&self.nodes[r], t_max)) {
                    (Some(a), Some(b)) => {
                        let (near, far, tf) = if a <= b { (l, r, b) } else { (r, l, a) };
                        if sp < stack.len() && spill.is_empty() {
                            stack[sp] = (far as u32, tf);
                            sp += 1;
                        } else {
                            spill.push((far as u32, tf));
                        }
                        i = near;
                        continue;
                    }
                    (Some(_), None) => {
                        i = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        i = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop, skipping boxes that a hit since pushing has put out of reach.
            loop {
                let (c, tn) = match spill.pop() {
                    Some(e) => e,
                    None if sp == 0 => return,
                    None => {
                        sp -= 1;
                        stack[sp]
                    }
                };
                if tn <= t_max {
                    i = c as usize;
                    break;
                }
            }
        }
    }
}

/// A ray in single precision for box tests.
#[derive(Clone, Copy, Debug)]
pub struct RayBox {
    /// The origin shifted by the padding that covers its rounding to `f32`, so that boxes
    /// are tested as if widened by it: `min - pad - o = min - origin_lo`, and likewise max.
    pub(crate) origin_lo: Vec3,
    pub(crate) origin_hi: Vec3,
    pub(crate) inv_dir: Vec3,
    pub(crate) t_min: f32,
}

/// Ize 2013 ("Robust BVH ray traversal"): widen the far distance by 1 + 2 gamma(3).
pub(crate) const SLAB_ROBUST: f32 = 1.0 + 2.0 * (3.0 * f32::EPSILON * 0.5) / (1.0 - 3.0 * f32::EPSILON * 0.5);

impl RayBox {
    pub fn new(ray: &crate::math::Ray) -> Self {
        let d = ray.dir.as_vec3();
        let pad = Vec3::splat((ray.origin.abs().max_element() * 2.0 * f32::EPSILON as f64) as f32);
        let (o, inv_dir) = (ray.origin.as_vec3(), Vec3::ONE / d);
        Self { origin_lo: o + pad, origin_hi: o - pad, inv_dir, t_min: ray.t_min as f32 }
    }

    /// Entry distance into the node's box, if it is entered before `t_max`.
    #[inline(always)]
    pub fn slab(&self, n: &Node, t_max: f32) -> Option<f32> {
        let t0 = (n.min - self.origin_lo) * self.inv_dir;
        let t1 = (n.max - self.origin_hi) * self.inv_dir;
        let near = t0.min(t1);
        let far = t0.max(t1);
        let tn = near.max_element().max(self.t_min);
        let tf = far.min_element().min(t_max) * SLAB_ROBUST;
        if tn <= tf { Some(tn) } else { None }
    }
}
