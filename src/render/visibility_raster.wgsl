// The visibility buffer rasterised in compute (visibility_raster.rs): what visibility.wgsl's
// fs_visibility writes, (draw + 1) << 24 | triangle of the nearest triangle per pixel, made by
// the compute rasteriser (raster_compute.wgsl) instead of a raster pass.
//
// Per frame: `cs_rasterise` per opaque draw keeps, per pixel, the nearest triangle by one 64-bit
// atomic max of (the complement of its depth's bits, no bias) << 32 | its visibility value (a tie
// between triangles at one depth goes to the largest value, the same way every frame); then
// `cs_resolve` writes the values into the visibility texture (0 where nothing was drawn) and
// zeroes the words for the next frame (so no clear of them is recorded).
//
// The module is shadow.wgsl (its uniform holds the camera's view-projection and the model's
// transform; the material's mask), raster_compute.wgsl, then this file.

@group(0) @binding(2) var visibility_out: texture_storage_2d<r32uint, write>;
@group(0) @binding(3) var<storage, read_write> value_words: array<atomic<u64>>;

const TRIANGLE_BITS: u32 = 24u;
const TRIANGLE_MASK: u32 = 0xffffffu;

fn target_size() -> vec2<u32> {
    return textureDimensions(visibility_out);
}

fn depth_bias(z_max: f32, slope: f32) -> f32 {
    return 0.0;
}

fn keep(t: Triangle, x: i32, y: i32, i: u32, kept: u32, bn: vec3<f32>) {
    let value = ((draw.id + 1u) << TRIANGLE_BITS) | (t.index & TRIANGLE_MASK);
    atomicMax(&value_words[i], (u64(kept) << 32u) | u64(value));
}

@compute @workgroup_size(8, 8)
fn cs_resolve(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = target_size();
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    // Read and put back to zero: the next frame's rasterising starts from cleared words.
    let value = u32(atomicExchange(&value_words[id.y * size.x + id.x], 0lu) & u64(0xffffffffu));
    textureStore(visibility_out, vec2<i32>(id.xy), vec4<u32>(value, 0u, 0u, 0u));
}
