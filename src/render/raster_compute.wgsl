// The compute rasteriser (raster_compute.rs) that the shadow maps (shadow_compute.wgsl) and the
// visibility buffer (visibility_raster.wgsl) share: the triangles of one draw, rasterised by
// `cs_rasterise` in one dispatch. Each triangle covers the texels whose centres it holds
// (watertight: an edge shared by two triangles is evaluated from the same two vertices in the
// same order by both, so a texel centre on it falls in exactly one or, when exactly on it, in
// both), and at each the including file's `keep` keeps what the nearest triangle leaves there by
// atomic maxima keyed on its depth (plus the including file's depth_bias, as the complement of
// its bits: `kept`) or on another distance: the shadow maps' depth and translucent entry, the
// visibility buffer's depth and triangle in one 64-bit word.
//
// Each triangle is rasterised by LANES invocations together, a row of its box each (below).
//
// The module is shadow.wgsl (the view's uniform `shadow`: view_proj and model; the material's
// mask), this file, then the including file, which declares group 0's bindings 2, 3 (and any
// past 5) and defines:
//   fn target_size() -> vec2<u32>                      the target's texels (x, y)
//   fn depth_bias(z_max: f32, slope: f32) -> f32       added to each depth kept
//   fn keep(t: Triangle, x: i32, y: i32, i: u32, kept: u32, b: vec3<f32>)
//                                                      every texel t covers (i: its index in
//                                                      the target, row by row; b: the texel
//                                                      centre's weights, summing to 1)

// One draw of the mesh (raster_compute::DrawInfo), at a dynamic offset.
struct DrawInfo {
    first_index: u32,
    triangles: u32,
    base_vertex: i32,
    // 1: alpha-masked (its holes draw nothing).
    masked: u32,
    // Workgroups along x of this dispatch (triangle = (wg.y · this + wg.x) · TRIANGLES_PER_GROUP + local / LANES).
    groups_x: u32,
    // 1: back faces are culled (front faces wind counter-clockwise in clip space, y up).
    cull: u32,
    // The draw's index in the mesh.
    id: u32,
}

// Per texel, the complement of the nearest depth's bits (0: nothing drawn).
@group(0) @binding(1) var<storage, read_write> depth_words: array<atomic<u32>>;
// gpu_mesh::GpuMesh's buffers: scene::mesh::Vertex as 14 floats, u32 indices.
@group(0) @binding(4) var<storage, read> vertex_words: array<f32>;
@group(0) @binding(5) var<storage, read> index_words: array<u32>;

@group(2) @binding(0) var<uniform> draw: DrawInfo;

const WORKGROUP: u32 = 64u;
const VERTEX_WORDS: u32 = 14u;

// A triangle on the target, in plain vectors (no arrays: indexed arrays of structs go to slow
// per-invocation memory on some drivers).
struct Triangle {
    // Its index in the draw, and its vertices (indices into vertex_words).
    index: u32,
    v: vec3<u32>,
    // Texel coordinates of the corners (x right, y down; texel centres at + 0.5).
    p0: vec2<f32>,
    p1: vec2<f32>,
    p2: vec2<f32>,
    // The corners' depths and 1/w.
    z: vec3<f32>,
    inv_w: vec3<f32>,
    // Twice the signed area in texels² (its sign: the winding on the target).
    area: f32,
    // The texel box whose centres may be inside (inclusive).
    lo: vec2<i32>,
    hi: vec2<i32>,
    // Added to the depth (depth_bias).
    bias: f32,
    drawn: bool,
}

fn model_position(vertex: u32) -> vec3<f32> {
    let b = vertex * VERTEX_WORDS;
    return vec3<f32>(vertex_words[b], vertex_words[b + 1u], vertex_words[b + 2u]);
}

fn world_position(vertex: u32) -> vec3<f32> {
    return (shadow.model * vec4<f32>(model_position(vertex), 1.0)).xyz;
}

fn vertex_uv(vertex: u32) -> vec2<f32> {
    let b = vertex * VERTEX_WORDS + 10u;
    return vec2<f32>(vertex_words[b], vertex_words[b + 1u]);
}

fn vertex_atlas_uv(vertex: u32) -> vec2<f32> {
    let b = vertex * VERTEX_WORDS + 12u;
    return vec2<f32>(vertex_words[b], vertex_words[b + 1u]);
}

// A vertex on the target: x, y in texels, z the depth, w = 1/w (≤ 0 behind the view).
fn project(vertex: u32, size: vec2<f32>) -> vec4<f32> {
    let clip = shadow.view_proj * vec4<f32>(world_position(vertex), 1.0);
    let inv_w = 1.0 / clip.w;
    let ndc = clip.xyz * inv_w;
    let xy = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * size;
    return vec4<f32>(xy, ndc.z, select(inv_w, -1.0, clip.w <= 0.0));
}

// The edge function of (a, b) at p, evaluated from the edge's two ends in one fixed order (the
// lexicographically smaller first) whichever way the triangle runs along it: both triangles that
// share an edge compute the same number, with opposite signs.
fn edge(a: vec2<f32>, b: vec2<f32>, p: vec2<f32>) -> f32 {
    let swap = a.x > b.x || (a.x == b.x && a.y > b.y);
    let lo = select(a, b, swap);
    let hi = select(b, a, swap);
    let e = (hi.x - lo.x) * (p.y - lo.y) - (hi.y - lo.y) * (p.x - lo.x);
    return select(e, -e, swap);
}

// Triangle `tri` of the draw on the target and its box; `drawn` false where it draws nothing
// (degenerate, a corner behind the view, culled, or off the target).
fn setup(tri: u32, size: vec2<u32>) -> Triangle {
    let first = draw.first_index + 3u * tri;
    let fsize = vec2<f32>(size);
    var t: Triangle;
    t.index = tri;
    t.v = vec3<u32>(
        u32(i32(index_words[first]) + draw.base_vertex),
        u32(i32(index_words[first + 1u]) + draw.base_vertex),
        u32(i32(index_words[first + 2u]) + draw.base_vertex),
    );
    let c0 = project(t.v.x, fsize);
    let c1 = project(t.v.y, fsize);
    let c2 = project(t.v.z, fsize);
    t.p0 = c0.xy;
    t.p1 = c1.xy;
    t.p2 = c2.xy;
    t.z = vec3<f32>(c0.z, c1.z, c2.z);
    t.inv_w = vec3<f32>(c0.w, c1.w, c2.w);
    t.area = edge(t.p0, t.p1, t.p2);
    let mn = min(t.p0, min(t.p1, t.p2));
    let mx = max(t.p0, max(t.p1, t.p2));
    // Texel centres x + 0.5 within [mn, mx] (clamped before the conversion: off-target corners).
    t.lo = vec2<i32>(ceil(clamp(mn - 0.5, vec2<f32>(0.0), fsize)));
    t.hi = vec2<i32>(floor(clamp(mx - 0.5, vec2<f32>(-1.0), fsize - 1.0)));
    // The depth's slope per texel (z is affine on the target).
    let d1 = t.p1 - t.p0;
    let d2 = t.p2 - t.p0;
    let z1 = t.z.y - t.z.x;
    let z2 = t.z.z - t.z.x;
    let inv_area = 1.0 / (d1.x * d2.y - d1.y * d2.x);
    let dzdx = (z1 * d2.y - z2 * d1.y) * inv_area;
    let dzdy = (z2 * d1.x - z1 * d2.x) * inv_area;
    let z_max = max(t.z.x, max(t.z.y, t.z.z));
    t.bias = depth_bias(z_max, max(abs(dzdx), abs(dzdy)));
    // With y down, a triangle counter-clockwise in clip space has a negative area here.
    let culled = draw.cull != 0u && t.area > 0.0;
    t.drawn = min(t.inv_w.x, min(t.inv_w.y, t.inv_w.z)) > 0.0 && abs(t.area) > 0.0
        && !culled && all(t.lo <= t.hi);
    return t;
}

// Barycentric weights of texel centre p (all ≥ 0 inside; the triangle's winding taken out).
fn weights(t: Triangle, p: vec2<f32>) -> vec3<f32> {
    let w = vec3<f32>(edge(t.p1, t.p2, p), edge(t.p2, t.p0, p), edge(t.p0, t.p1, p));
    return w * sign(t.area);
}

// Normalised weights made perspective-correct (for what the projection divided by w).
fn perspective(t: Triangle, b: vec3<f32>) -> vec3<f32> {
    let q = b * t.inv_w;
    return q / (q.x + q.y + q.z);
}

fn uv_at(t: Triangle, p: vec2<f32>) -> vec2<f32> {
    let b = perspective(t, weights(t, p) / abs(t.area));
    return b.x * vertex_uv(t.v.x) + b.y * vertex_uv(t.v.y) + b.z * vertex_uv(t.v.z);
}

// Alpha-masked materials: the mask's holes (shadow.wgsl's masked_out), the albedo map read with
// the UV's derivatives per texel.
fn masked_out_at(t: Triangle, p: vec2<f32>) -> bool {
    var alpha = material.base_color.a;
    if (material.maps.x > 0.5) {
        let uv = uv_at(t, p);
        let dx = uv_at(t, p + vec2<f32>(1.0, 0.0)) - uv;
        let dy = uv_at(t, p + vec2<f32>(0.0, 1.0)) - uv;
        alpha *= textureSampleGrad(albedo_map, material_sampler, uv, dx, dy).a;
    }
    return alpha < material.shading.w;
}

// One texel of a triangle, kept if it is the nearest.
fn texel(t: Triangle, x: i32, y: i32, size: vec2<u32>) {
    let p = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5);
    let b = weights(t, p);
    if (min(b.x, min(b.y, b.z)) < 0.0) {
        return;
    }
    let bn = b / abs(t.area);
    let z = dot(bn, t.z);
    // Depth clipping: the raster pipeline draws only depths in [0, 1].
    if (z < 0.0 || z > 1.0) {
        return;
    }
    if (draw.masked != 0u && masked_out_at(t, p)) {
        return;
    }
    let kept = ~bitcast<u32>(clamp(z + t.bias, 0.0, 1.0));
    keep(t, x, y, u32(y) * size.x + u32(x), kept, bn);
}

// LANES invocations share a triangle, each taking every LANES-th row of its box: a head's
// triangles cover tens to hundreds of texels, and one invocation per triangle leaves the card
// nearly idle (measured on the H100: 1.0 ms for a 2048² shadow layer, against 0.48 raster).
// Triangles whose box is taller than TALL_ROWS rows are queued in workgroup memory and done by
// the whole workgroup, a row an invocation.
const LANES: u32 = 16u;
const TRIANGLES_PER_GROUP: u32 = WORKGROUP / LANES;
const TALL_ROWS: i32 = 64;

var<workgroup> queued: array<u32, TRIANGLES_PER_GROUP>;
var<workgroup> queued_count: atomic<u32>;
var<workgroup> queued_total: u32;

// Rows first, first + step, … of the triangle's box.
fn rows(t: Triangle, first: i32, step: i32, size: vec2<u32>) {
    for (var y = t.lo.y + first; y <= t.hi.y; y += step) {
        for (var x = t.lo.x; x <= t.hi.x; x++) {
            texel(t, x, y, size);
        }
    }
}

@compute @workgroup_size(64)
fn cs_rasterise(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) local: u32) {
    let size = target_size();
    if (local == 0u) {
        atomicStore(&queued_count, 0u);
    }
    workgroupBarrier();
    let lane = local % LANES;
    let tri = (wg.y * draw.groups_x + wg.x) * TRIANGLES_PER_GROUP + local / LANES;
    var t: Triangle;
    if (tri < draw.triangles) {
        t = setup(tri, size);
    }
    if (t.drawn) {
        if (t.hi.y - t.lo.y < TALL_ROWS) {
            rows(t, i32(lane), i32(LANES), size);
        } else if (lane == 0u) {
            queued[atomicAdd(&queued_count, 1u)] = tri;
        }
    }
    workgroupBarrier();
    if (local == 0u) {
        queued_total = atomicLoad(&queued_count);
    }
    let count = workgroupUniformLoad(&queued_total);
    for (var k = 0u; k < count; k++) {
        let tall = setup(queued[k], size);
        rows(tall, i32(local), i32(WORKGROUP), size);
    }
}
