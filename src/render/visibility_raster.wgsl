// The visibility buffer rasterised in compute (visibility_raster.rs): what visibility.wgsl's
// fs_visibility writes, (draw + 1) << 24 | triangle of the nearest triangle per pixel, made by
// the compute rasteriser (raster_compute.wgsl) instead of a raster pass.
//
// Per frame: `cs_rasterise` phase 0 (the nearest depth per pixel, no bias) and phase 1 (where a
// triangle's depth won, the largest visibility value by an atomic max: a tie between triangles at
// one depth goes the same way every frame), per opaque draw; then `cs_resolve` writes the values
// into the visibility texture (0 where nothing was drawn).
//
// The module is shadow.wgsl (its uniform holds the camera's view-projection and the model's
// transform; the material's mask), raster_compute.wgsl, then this file.

@group(0) @binding(2) var visibility_out: texture_storage_2d<r32uint, write>;
@group(0) @binding(3) var<storage, read_write> value_words: array<atomic<u32>>;

const TRIANGLE_BITS: u32 = 24u;
const TRIANGLE_MASK: u32 = 0xffffffu;

fn target_size() -> vec2<u32> {
    return textureDimensions(visibility_out);
}

fn depth_bias(z_max: f32, slope: f32) -> f32 {
    return 0.0;
}

fn keep_nearest(t: Triangle, x: i32, y: i32, bn: vec3<f32>) {}

fn write_entry(t: Triangle, x: i32, y: i32, bn: vec3<f32>) {
    let value = ((draw.id + 1u) << TRIANGLE_BITS) | (t.index & TRIANGLE_MASK);
    atomicMax(&value_words[u32(y) * target_size().x + u32(x)], value);
}

@compute @workgroup_size(8, 8)
fn cs_resolve(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = target_size();
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let value = atomicLoad(&value_words[id.y * size.x + id.x]);
    textureStore(visibility_out, vec2<i32>(id.xy), vec4<u32>(value, 0u, 0u, 0u));
}
