// The shadow maps and translucent shadow maps rasterised in compute (shadow_compute.rs): the
// same two layers shadow.wgsl's raster passes make, written at the compute rate by the compute
// rasteriser (raster_compute.wgsl).
//
// Per layer, one dispatch a draw: `cs_rasterise` keeps per texel
// 1. the nearest depth, with the raster pass's depth bias (constant · r + slope · max |∂z|), in
//    `depth_words` (the complement of its bits: an atomic max), and
// 2. the translucent entry of the surface nearest the light, in `tsm_words`, by one 64-bit atomic
//    max of (the complement of its distance from the light, ordered as bits) << 32 | its atlas UV
//    (pack2x16unorm; NO_ENTRY where the triangle has none), both interpolated
//    perspective-correctly: the entry and its distance together, in the pass that keeps the
//    depth (the raster pipeline draws the entries in a second pass against its depth). Along a
//    texel's ray from the light, the nearest by depth is the nearest by distance; the depth bias
//    is left out of the entries. A word of 0 is a texel nothing was drawn into.
// The frame reads both words as they are (common.wgsl); `cs_resolve` writes the depth and
// translucent layers from them on demand (tests, debugging: shadow_compute.rs).
//
// The module is shadow.wgsl (the light's uniform, the material's mask, light_distance, NO_ENTRY),
// raster_compute.wgsl, then this file (shadow_compute.rs).

@group(0) @binding(2) var depth_out: texture_storage_2d<r32float, write>;
@group(0) @binding(3) var tsm_out: texture_storage_2d<rg32uint, write>;
@group(0) @binding(6) var<storage, read_write> tsm_words: array<atomic<u64>>;

// The depth bias, set from shadow::DEPTH_BIAS (the raster pipelines' own): constant (units of r,
// the depth format's resolution at the triangle's largest depth) and slope scale.
override BIAS_CONSTANT: f32;
override BIAS_SLOPE: f32;

fn target_size() -> vec2<u32> {
    return textureDimensions(depth_out);
}

fn depth_bias(z_max: f32, slope: f32) -> f32 {
    // r = 2^(e − 23) for the exponent e of z_max: its exponent field less 23, no mantissa.
    let e = (bitcast<u32>(max(z_max, 1e-30)) >> 23u) & 0xffu;
    let r = bitcast<f32>((max(e, 24u) - 23u) << 23u);
    return BIAS_CONSTANT * r + BIAS_SLOPE * slope;
}

// Texel (x, y) of triangle t, index i (b: the texel centre's weights): its depth kept if it is the
// nearest so far, its entry if it is the nearest to the light.
fn keep(t: Triangle, x: i32, y: i32, i: u32, kept: u32, bn: vec3<f32>) {
    atomicMax(&depth_words[i], kept);
    let bp = perspective(t, bn);
    let atlas_uv = bp.x * vertex_atlas_uv(t.v.x) + bp.y * vertex_atlas_uv(t.v.y)
        + bp.z * vertex_atlas_uv(t.v.z);
    let world = bp.x * world_position(t.v.x) + bp.y * world_position(t.v.y)
        + bp.z * world_position(t.v.z);
    let uv = select(NO_ENTRY, pack2x16unorm(atlas_uv), atlas_uv.x >= 0.0);
    let near = ~ordered_bits(light_distance(shadow.light, world));
    atomicMax(&tsm_words[i], (u64(near) << 32u) | u64(uv));
}

@compute @workgroup_size(8, 8)
fn cs_resolve(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = target_size();
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let i = id.y * size.x + id.x;
    let kept = atomicLoad(&depth_words[i]);
    let depth = select(bitcast<f32>(~kept), 1.0, kept == 0u);
    textureStore(depth_out, vec2<i32>(id.xy), vec4<f32>(depth, 0.0, 0.0, 0.0));
    // The translucent layer as the raster passes leave it: no entry where nothing was drawn.
    let entry = atomicLoad(&tsm_words[i]);
    let near = u32(entry >> 32u);
    var out = vec2<u32>(NO_ENTRY, 0u);
    if (near != 0u) {
        out = vec2<u32>(u32(entry & u64(0xffffffffu)), bitcast<u32>(from_ordered_bits(~near)));
    }
    textureStore(tsm_out, vec2<i32>(id.xy), vec4<u32>(out, 0u, 0u));
}
