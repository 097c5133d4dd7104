// ---- the half-resolution layers kept in storage buffers (gaussian_chain/half.rs)
// A layer is vec4<f32> a texel, row by row, side step.resolution.z (the blurs) or half the side of
// the texture beside it (the downsampling). The same kernels as the chain's texture layers' (blur,
// blur_tiled, downsample), the same arithmetic: only where the texels are kept differs. The v
// step of each Gaussian also publishes its layer (Step.resolution.w = 1): the texels rounded to
// Rgba16Float into a filterable half-resolution layer, which the frame samples directly (no
// layer is brought back to the atlas's resolution).

@group(0) @binding(8) var<storage, read> src_words: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read> stretch_words: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read_write> dst_words: array<vec4<f32>>;
@group(0) @binding(11) var published: texture_storage_2d<rgba16float, write>;

// Texel p (index i) of the step's result; published too by the v steps. The last Gaussian's v
// step keeps no words (Step.taps.y: no later step reads them).
fn put(i: u32, p: vec2<i32>, v: vec4<f32>) {
    if (step.taps.y < 0.5) {
        dst_words[i] = v;
    }
    if (step.resolution.w > 0.5) {
        textureStore(published, p, stored(v));
    }
}

fn word_at(p: vec2<i32>, side: i32) -> vec4<f32> {
    return src_words[u32(p.y * side + p.x)];
}

// Taps −j and +j of texel p, clamped at the layer's edges.
fn word_pair(p: vec2<i32>, axis: vec2<i32>, j: i32, side: i32) -> vec4<f32> {
    let limit = vec2<i32>(side - 1);
    return word_at(clamp(p - axis * j, vec2<i32>(0), limit), side)
        + word_at(clamp(p + axis * j, vec2<i32>(0), limit), side);
}

@compute @workgroup_size(8, 8)
fn blur_words(@builtin(global_invocation_id) id: vec3<u32>) {
    let side = i32(step.resolution.z);
    let p = vec2<i32>(id.xy);
    if (p.x >= side || p.y >= side) {
        return;
    }
    let i = u32(p.y * side + p.x);
    let horizontal = step.params.y < 0.5;
    let axis = select(vec2<i32>(0, 1), vec2<i32>(1, 0), horizontal);
    let sigma = sigma_for(stretch_words[i], horizontal);
    let f_c = src_words[i];
    if (sigma < 1e-3) {
        put(i, p, f_c);
        return;
    }
    // Taps `stride` texels apart where the source is smooth over them (Step.taps.x; as
    // skin::kernel::stride_at): the kernel of σ/stride over them has variance σ².
    let stride = i32(max(floor(sigma * step.taps.x), 1.0));
    let sigma_taps = sigma / f32(stride);
    let along = axis * stride;
    let radius = kernel_radius(sigma_taps);
    if (radius == 1) {
        let limit = vec2<i32>(side - 1);
        let f_minus = word_at(clamp(p - along, vec2<i32>(0), limit), side);
        let f_plus = word_at(clamp(p + along, vec2<i32>(0), limit), side);
        put(i, p, three_tap_blur(f_minus, f_c, f_plus, sigma_taps));
        return;
    }
    var k = kernel_start(sigma_taps, f_c);
    var j = 1;
    while (j < radius) {
        let a = word_pair(p, along, j, side);
        let b = word_pair(p, along, j + 1, side);
        kernel_pair(&k, j, a);
        kernel_pair(&k, j + 1, b);
        j += 2;
    }
    if (j == radius) {
        kernel_pair(&k, j, word_pair(p, along, j, side));
    }
    put(i, p, kernel_result(k, sigma_taps, radius));
}

// blur_tiled's runs (its workgroup line), read from and written to words.
@compute @workgroup_size(256)
fn blur_words_tiled(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_id) local: vec3<u32>) {
    let side = i32(step.resolution.z);
    let horizontal = step.params.y < 0.5;
    let axis = select(vec2<i32>(0, 1), vec2<i32>(1, 0), horizontal);
    let across = vec2<i32>(1) - axis;
    let start = i32(group.x) * TILE;
    let row = i32(group.y);
    for (var k = i32(local.x); k < LINE; k += TILE) {
        let t = clamp(start - MAX_TILE_RADIUS + k, 0, side - 1);
        line[k] = word_at(axis * t + across * row, side);
    }
    workgroupBarrier();
    let t = start + i32(local.x);
    if (t >= side || row >= side) {
        return;
    }
    let p = axis * t + across * row;
    let i = u32(p.y * side + p.x);
    let centre = i32(local.x) + MAX_TILE_RADIUS;
    let f_c = line[centre];
    let sigma = sigma_for(stretch_words[i], horizontal);
    if (sigma < 1e-3) {
        put(i, p, f_c);
        return;
    }
    let radius = min(kernel_radius(sigma), MAX_TILE_RADIUS);
    if (radius == 1) {
        put(i, p, three_tap_blur(line[centre - 1], f_c, line[centre + 1], sigma));
        return;
    }
    var k = kernel_start(sigma, f_c);
    var j = 1;
    while (j < radius) {
        let a = line[centre - j] + line[centre + j];
        let b = line[centre - j - 1] + line[centre + j + 1];
        kernel_pair(&k, j, a);
        kernel_pair(&k, j + 1, b);
        j += 2;
    }
    if (j == radius) {
        kernel_pair(&k, j, line[centre - j] + line[centre + j]);
    }
    put(i, p, kernel_result(k, sigma, radius));
}

// A half-resolution texel is the mean of its 2×2 atlas texels (clamped at the atlas's edge), and
// the frame reads the published layers bilinearly. At the atlas texels' centres (where
// measure-profile reads them), along each axis the 2-texel box adds ¼ atlas texel² of variance (a
// smooth signal's, over the box's phases), and the interpolation t(1 − t) half texels² at t = ¼ or
// ¾: 3/16 half texel² = ¾ atlas texel². Together one atlas texel², ¼ half texel², which the first
// half-resolution step leaves out (Step.resolution.y), so that a layer read there has the
// Gaussian's variance. (Between the centres the interpolation adds 0 to ¼ half texel²; a
// full-resolution layer read between its texels gets 0 to ¼ atlas texel² the same way.)

// The mean of 2×2 texels of src (the atlas's side, even) into words.
@compute @workgroup_size(8, 8)
fn downsample_words(@builtin(global_invocation_id) id: vec3<u32>) {
    let limit = vec2<i32>(textureDimensions(src)) - 1;
    let side = (limit.x + 1) / 2;
    let p = vec2<i32>(id.xy);
    if (p.x >= side || p.y >= side) {
        return;
    }
    let q = 2 * p;
    let sum = textureLoad(src, q, 0) + textureLoad(src, min(q + vec2<i32>(1, 0), limit), 0)
        + textureLoad(src, min(q + vec2<i32>(0, 1), limit), 0)
        + textureLoad(src, min(q + vec2<i32>(1, 1), limit), 0);
    dst_words[u32(p.y * side + p.x)] = 0.25 * sum;
}
