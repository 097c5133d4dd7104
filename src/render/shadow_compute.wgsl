// The shadow maps and translucent shadow maps rasterised in compute (shadow_compute.rs): the
// same two layers shadow.wgsl's raster passes make, written at the compute rate by the compute
// rasteriser (raster_compute.wgsl).
//
// Per layer, three dispatches:
// 1. `cs_rasterise`, phase 0, per draw: the nearest depth per texel, with the raster pass's depth
//    bias (constant · r + slope · max |∂z|).
// 2. `cs_resolve`, per texel: the depth layer (1 where nothing was drawn, as the raster pass's
//    clear).
// 3. `cs_rasterise`, phase 1: where a triangle's depth is the one kept, the entry: its atlas UV and
//    its distance from the light, interpolated perspective-correctly (or "no entry" where the
//    triangle has no atlas UV). Every texel with a depth below 1 gets one; the others keep what an
//    earlier frame left, and the readers (common.wgsl's thinnest_crossing) take a depth of 1 as
//    no entry, so the layer is never cleared (a full layer's store fewer each frame).
//
// The module is shadow.wgsl (the light's uniform, the material's mask, light_distance, NO_ENTRY),
// raster_compute.wgsl, then this file (shadow_compute.rs).

@group(0) @binding(2) var depth_out: texture_storage_2d<r32float, write>;
@group(0) @binding(3) var tsm_out: texture_storage_2d<rg32uint, write>;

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

// The translucent entry of texel (x, y), where triangle t's depth won.
fn write_entry(t: Triangle, x: i32, y: i32, bn: vec3<f32>) {
    let bp = perspective(t, bn);
    let atlas_uv = bp.x * vertex_atlas_uv(t.v.x) + bp.y * vertex_atlas_uv(t.v.y)
        + bp.z * vertex_atlas_uv(t.v.z);
    var entry = vec2<u32>(NO_ENTRY, 0u);
    if (atlas_uv.x >= 0.0) {
        let world = bp.x * world_position(t.v.x) + bp.y * world_position(t.v.y)
            + bp.z * world_position(t.v.z);
        entry = vec2<u32>(pack2x16unorm(atlas_uv), bitcast<u32>(light_distance(shadow.light, world)));
    }
    textureStore(tsm_out, vec2<i32>(x, y), vec4<u32>(entry, 0u, 0u));
}

@compute @workgroup_size(8, 8)
fn cs_resolve(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = target_size();
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let kept = atomicLoad(&depth_words[id.y * size.x + id.x]);
    let depth = select(bitcast<f32>(~kept), 1.0, kept == 0u);
    textureStore(depth_out, vec2<i32>(id.xy), vec4<f32>(depth, 0.0, 0.0, 0.0));
}
