//! A bounding-volume hierarchy over triangles, for the two questions the reference asks of a mesh:
//! does a shadow ray hit anything, and which triangles come within a distance of a point.

use glam::Vec3;

#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first triangle in `order`; inner node: index of the left child (the right follows
    /// the left subtree, at `right`).
    first: u32,
    /// Leaf: number of triangles (> 0); inner node: 0.
    count: u32,
    right: u32,
}

/// The tree over a slice of triangles (mm, or whatever unit the triangles are in); queries
/// answer with indices into that slice.
pub struct Bvh {
    nodes: Vec<Node>,
    /// Triangle indices (into the slice the tree was built over), in leaf order.
    order: Vec<u32>,
    /// The triangles, in leaf order.
    tris: Vec<[Vec3; 3]>,
}

const LEAF_SIZE: usize = 4;

impl Bvh {
    /// Builds the tree (leaves of up to 4 triangles, split at the median centroid of the longest
    /// axis); an empty slice gives a tree that nothing hits.
    pub fn new(triangles: &[[Vec3; 3]]) -> Self {
        let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
        let centroids: Vec<Vec3> = triangles
            .iter()
            .map(|t| (t[0] + t[1] + t[2]) / 3.0)
            .collect();
        let mut nodes = Vec::with_capacity(2 * triangles.len() / LEAF_SIZE + 1);
        if !triangles.is_empty() {
            build(&mut nodes, &mut order, 0, triangles, &centroids);
        }
        let tris = order.iter().map(|&i| triangles[i as usize]).collect();
        Self { nodes, order, tris }
    }

    /// Whether the segment `origin + t·dir`, 0 < t < `t_max`, hits a triangle other than `skip`.
    pub fn any_hit(&self, origin: Vec3, dir: Vec3, t_max: f32, skip: u32) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let inv = Vec3::new(1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z);
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if !ray_box(origin, inv, node.min, node.max, t_max) {
                continue;
            }
            if node.count > 0 {
                for k in node.first..node.first + node.count {
                    if self.order[k as usize] != skip
                        && ray_triangle(origin, dir, &self.tris[k as usize], t_max)
                    {
                        return true;
                    }
                }
            } else if top + 2 <= stack.len() {
                stack[top] = node.first;
                stack[top + 1] = node.right;
                top += 2;
            }
        }
        false
    }

    /// Every triangle within `radius` of `p`, with its distance, appended to `out`.
    pub fn within(&self, p: Vec3, radius: f32, out: &mut Vec<(u32, f32)>) {
        if self.nodes.is_empty() {
            return;
        }
        let r2 = radius * radius;
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            let d = (node.min - p).max(Vec3::ZERO).max(p - node.max);
            if d.length_squared() > r2 {
                continue;
            }
            if node.count > 0 {
                for k in node.first..node.first + node.count {
                    let q = closest_point_on_triangle(p, &self.tris[k as usize]);
                    let d2 = (q - p).length_squared();
                    if d2 <= r2 {
                        out.push((self.order[k as usize], d2.sqrt()));
                    }
                }
            } else if top + 2 <= stack.len() {
                stack[top] = node.first;
                stack[top + 1] = node.right;
                top += 2;
            }
        }
    }
}

fn build(
    nodes: &mut Vec<Node>,
    order: &mut [u32],
    offset: usize,
    tris: &[[Vec3; 3]],
    centroids: &[Vec3],
) -> u32 {
    let (mut min, mut max) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    let (mut cmin, mut cmax) = (min, max);
    for &i in order.iter() {
        for v in &tris[i as usize] {
            min = min.min(*v);
            max = max.max(*v);
        }
        cmin = cmin.min(centroids[i as usize]);
        cmax = cmax.max(centroids[i as usize]);
    }
    let index = nodes.len() as u32;
    nodes.push(Node {
        min,
        max,
        first: offset as u32,
        count: order.len() as u32,
        right: 0,
    });
    let extent = cmax - cmin;
    if order.len() <= LEAF_SIZE || extent.max_element() <= 0.0 {
        return index;
    }
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| {
        centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
    });
    let (left, right) = order.split_at_mut(mid);
    let l = build(nodes, left, offset, tris, centroids);
    let r = build(nodes, right, offset + mid, tris, centroids);
    nodes[index as usize] = Node {
        min,
        max,
        first: l,
        count: 0,
        right: r,
    };
    index
}

#[inline]
fn ray_box(o: Vec3, inv: Vec3, min: Vec3, max: Vec3, t_max: f32) -> bool {
    let t0 = (min - o) * inv;
    let t1 = (max - o) * inv;
    let tmin = t0.min(t1).max_element().max(0.0);
    let tmax = t0.max(t1).min_element().min(t_max);
    // NaN (a zero direction component on the slab's plane) counts as a hit.
    tmin <= tmax || tmin.is_nan() || tmax.is_nan()
}

/// Möller–Trumbore, hits with 0 < t < t_max.
#[inline]
fn ray_triangle(o: Vec3, d: Vec3, t: &[Vec3; 3], t_max: f32) -> bool {
    let e1 = t[1] - t[0];
    let e2 = t[2] - t[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return false;
    }
    let inv = 1.0 / det;
    let s = o - t[0];
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let dist = e2.dot(q) * inv;
    dist > 0.0 && dist < t_max
}

/// The point of triangle `t` nearest to `p` (Ericson, Real-Time Collision Detection, 5.1.5).
pub fn closest_point_on_triangle(p: Vec3, t: &[Vec3; 3]) -> Vec3 {
    let (a, b, c) = (t[0], t[1], t[2]);
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + ab * v;
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + ac * w;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + (c - b) * w;
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    a + ab * v + ac * w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> Vec<[Vec3; 3]> {
        let mut out = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (x, y) = (i as f32, j as f32);
                out.push([
                    Vec3::new(x, y, 0.0),
                    Vec3::new(x + 1.0, y, 0.0),
                    Vec3::new(x, y + 1.0, 0.0),
                ]);
                out.push([
                    Vec3::new(x + 1.0, y, 0.0),
                    Vec3::new(x + 1.0, y + 1.0, 0.0),
                    Vec3::new(x, y + 1.0, 0.0),
                ]);
            }
        }
        out
    }

    #[test]
    fn queries_match_brute_force() {
        let tris = grid(20);
        let bvh = Bvh::new(&tris);
        let p = Vec3::new(7.3, 9.1, 0.4);
        let mut got = Vec::new();
        bvh.within(p, 3.0, &mut got);
        let mut got: Vec<u32> = got.into_iter().map(|(i, _)| i).collect();
        got.sort();
        let want: Vec<u32> = (0..tris.len() as u32)
            .filter(|&i| (closest_point_on_triangle(p, &tris[i as usize]) - p).length() <= 3.0)
            .collect();
        assert_eq!(got, want);
        assert!(bvh.any_hit(Vec3::new(5.2, 5.3, 1.0), Vec3::NEG_Z, 10.0, u32::MAX));
        assert!(!bvh.any_hit(Vec3::new(5.2, 5.3, 1.0), Vec3::Z, 10.0, u32::MAX));
        assert!(!bvh.any_hit(Vec3::new(5.2, 5.3, 1.0), Vec3::NEG_Z, 0.5, u32::MAX));
        assert!(!bvh.any_hit(Vec3::new(25.0, 5.3, 1.0), Vec3::NEG_Z, 10.0, u32::MAX));
    }
}
