// One separable step of the Gaussian chain: blur along u or v by a Gaussian of standard deviation
// sigma_mm, whose width in texels at each texel is sigma_mm over that texel's stretch (mm per
// texel) in the blur direction, with blur_kernel.wgsl's exact-variance kernel.

struct Step {
    // x: sigma (mm); y: direction (0 = u, 1 = v); z: use the stretch map (1) or nominal_mm (0);
    // w: nominal mm per texel
    params: vec4<f32>,
    // x: this layer's texels per atlas texel along a side (1, or ½ at half resolution: mm per
    // texel are the atlas's over it); y: variance (this layer's texels²) the step leaves out,
    // because resampling adds it (see `downsample`); z: the layer's side in texels (read by
    // the kernels of layers kept in storage buffers, gaussian_chain/half_words.wgsl)
    resolution: vec4<f32>,
    // x: the spacing of the taps over σ (skin::kernel::tap_stride_factor; 0: unit taps), read by
    // the per-texel kernel of layers kept in storage buffers (gaussian_chain/half_words.wgsl);
    // y: 1 where such a step keeps no words (the last Gaussian's v step only publishes)
    taps: vec4<f32>,
}

@group(0) @binding(0) var<uniform> step: Step;
@group(0) @binding(1) var src: texture_2d<f32>;
@group(0) @binding(2) var stretch: texture_2d<f32>;
@group(0) @binding(3) var dst: texture_storage_2d<rgba16float, write>;

// The width of the blur at texel p, in texels along the blur direction.
fn sigma_at(p: vec2<i32>, horizontal: bool) -> f32 {
    return sigma_for(textureLoad(stretch, p, 0), horizontal);
}

// The same from the texel's stretch level s (read where the layer is kept).
fn sigma_for(s: vec4<f32>, horizontal: bool) -> f32 {
    var mm_per_texel = step.params.w;
    if (step.params.z > 0.5) {
        // The stretch levels are blurred like the irradiance, coverage in w: outside the charts
        // they fall toward zero, so divide by the blurred coverage (else σ in texels blows up at
        // chart borders), and keep away from texels the charts barely reach.
        if (s.w > 0.05) {
            let sd = select(s.y, s.x, horizontal) / s.w;
            if (sd > 0.0) {
                mm_per_texel = sd;
            }
        }
    }
    let sigma = step.params.x * step.resolution.x / max(mm_per_texel, 1e-6);
    return sqrt(max(sigma * sigma - step.resolution.y, 0.0));
}

// One texel per invocation, every tap a texture load.
@compute @workgroup_size(8, 8)
fn blur(@builtin(global_invocation_id) id: vec3<u32>) {
    let dims = vec2<i32>(textureDimensions(src));
    let p = vec2<i32>(id.xy);
    if (p.x >= dims.x || p.y >= dims.y) {
        return;
    }
    let horizontal = step.params.y < 0.5;
    let axis = select(vec2<i32>(0, 1), vec2<i32>(1, 0), horizontal);
    let sigma = sigma_at(p, horizontal);
    if (sigma < 1e-3) {
        textureStore(dst, p, stored(textureLoad(src, p, 0)));
        return;
    }
    let radius = kernel_radius(sigma);
    let limit = dims - 1;
    if (radius == 1) {
        let f_minus = textureLoad(src, clamp(p - axis, vec2<i32>(0), limit), 0);
        let f_plus = textureLoad(src, clamp(p + axis, vec2<i32>(0), limit), 0);
        textureStore(dst, p, stored(three_tap_blur(f_minus, textureLoad(src, p, 0), f_plus, sigma)));
        return;
    }
    var k = kernel_start(sigma, textureLoad(src, p, 0));
    // Two pairs an iteration: four loads in flight.
    var j = 1;
    while (j < radius) {
        let a = tap_pair(p, axis, j, limit);
        let b = tap_pair(p, axis, j + 1, limit);
        kernel_pair(&k, j, a);
        kernel_pair(&k, j + 1, b);
        j += 2;
    }
    if (j == radius) {
        kernel_pair(&k, j, tap_pair(p, axis, j, limit));
    }
    textureStore(dst, p, stored(kernel_result(k, sigma, radius)));
}

// Taps −j and +j of texel p, clamped at the atlas's edges.
fn tap_pair(p: vec2<i32>, axis: vec2<i32>, j: i32, limit: vec2<i32>) -> vec4<f32> {
    return textureLoad(src, clamp(p - axis * j, vec2<i32>(0), limit), 0)
        + textureLoad(src, clamp(p + axis * j, vec2<i32>(0), limit), 0);
}

// The same blur with taps j and j + 1 read as one bilinear sample at their weights' centroid, on
// either side (BlurTaps::Linear): half the reads, the weights computed first (the moments need
// every g_j before any weight is known). Only for filterable layers (the chain's Rgba16Float).
@group(0) @binding(7) var src_sampler: sampler;

@compute @workgroup_size(8, 8)
fn blur_linear(@builtin(global_invocation_id) id: vec3<u32>) {
    let dims = vec2<i32>(textureDimensions(src));
    let p = vec2<i32>(id.xy);
    if (p.x >= dims.x || p.y >= dims.y) {
        return;
    }
    let horizontal = step.params.y < 0.5;
    let axis = select(vec2<i32>(0, 1), vec2<i32>(1, 0), horizontal);
    let sigma = sigma_at(p, horizontal);
    let f_c = textureLoad(src, p, 0);
    if (sigma < 1e-3) {
        textureStore(dst, p, stored(f_c));
        return;
    }
    let radius = kernel_radius(sigma);
    let limit = dims - 1;
    if (radius == 1) {
        let f_minus = textureLoad(src, clamp(p - axis, vec2<i32>(0), limit), 0);
        let f_plus = textureLoad(src, clamp(p + axis, vec2<i32>(0), limit), 0);
        textureStore(dst, p, stored(three_tap_blur(f_minus, f_c, f_plus, sigma)));
        return;
    }
    var moments = kernel_start(sigma, f_c);
    for (var j = 1; j <= radius; j++) {
        kernel_moments(&moments, j);
    }
    let w = kernel_weights(moments, sigma, radius);
    // The weights again from the start of the recurrence: g_j (1 + c(j² − V)).
    var q = kernel_start(sigma, f_c);
    // f_c plus the weighted differences, as kernel_result (a flat region keeps its value).
    var acc = vec4<f32>(0.0);
    let centre = vec2<f32>(p) + 0.5;
    let inv_dims = 1.0 / vec2<f32>(dims);
    for (var j = 1; j <= radius; j += 2) {
        let w1 = kernel_moments(&q, j) * (1.0 + w.c * (f32(j * j) - w.v));
        var w2 = 0.0;
        if (j < radius) {
            w2 = kernel_moments(&q, j + 1) * (1.0 + w.c * (f32((j + 1) * (j + 1)) - w.v));
        }
        let pair = w1 + w2;
        let d = vec2<f32>(axis) * (f32(j) + select(0.0, w2 / pair, pair > 0.0));
        // Past the atlas's edge the sampler clamps, as the loads do.
        acc += pair * (textureSampleLevel(src, src_sampler, (centre - d) * inv_dims, 0.0)
            + textureSampleLevel(src, src_sampler, (centre + d) * inv_dims, 0.0) - 2.0 * f_c);
    }
    textureStore(dst, p, stored(f_c + acc * w.inv_s0));
}

// The same blur, a run of TILE texels along the blur direction per workgroup: the run and
// MAX_TILE_RADIUS texels on either side are loaded once into workgroup memory (clamped at the
// atlas's edges, as `blur` clamps), and the taps read from there.
const TILE: i32 = 256;
const MAX_TILE_RADIUS: i32 = 256;
const LINE: i32 = TILE + 2 * MAX_TILE_RADIUS;
var<workgroup> line: array<vec4<f32>, LINE>;

@compute @workgroup_size(256)
fn blur_tiled(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_id) local: vec3<u32>) {
    let dims = vec2<i32>(textureDimensions(src));
    let horizontal = step.params.y < 0.5;
    let axis = select(vec2<i32>(0, 1), vec2<i32>(1, 0), horizontal);
    let across = vec2<i32>(1) - axis;
    let line_length = select(dims.y, dims.x, horizontal);
    let start = i32(group.x) * TILE;
    let row = i32(group.y);
    for (var k = i32(local.x); k < LINE; k += TILE) {
        let t = clamp(start - MAX_TILE_RADIUS + k, 0, line_length - 1);
        line[k] = textureLoad(src, axis * t + across * row, 0);
    }
    workgroupBarrier();
    let i = start + i32(local.x);
    if (i >= line_length || row >= select(dims.x, dims.y, horizontal)) {
        return;
    }
    let p = axis * i + across * row;
    let centre = i32(local.x) + MAX_TILE_RADIUS;
    let f_c = line[centre];
    let sigma = sigma_at(p, horizontal);
    if (sigma < 1e-3) {
        textureStore(dst, p, stored(f_c));
        return;
    }
    let radius = min(kernel_radius(sigma), MAX_TILE_RADIUS);
    if (radius == 1) {
        textureStore(dst, p, stored(three_tap_blur(line[centre - 1], f_c, line[centre + 1], sigma)));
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
    textureStore(dst, p, stored(kernel_result(k, sigma, radius)));
}

// ---- the weighted sum Σ wᵢ Gaussianᵢ in atlas space (for measurement and the reference) ----
struct Weights {
    // rgb weight, a unused
    w: array<vec4<f32>, 8>,
    // x: how many Gaussians; y: the first at half resolution (x when none)
    count: vec4<u32>,
}
@group(0) @binding(4) var<uniform> weights: Weights;
@group(0) @binding(5) var gaussians: texture_2d_array<f32>;
@group(0) @binding(6) var sum_out: texture_storage_2d<rgba32float, write>;
// The half-resolution Gaussians' published layers (Gaussians count.y..), read at the atlas
// texels' centres through src_sampler (bilinear, clamped) as the frame reads them.
@group(0) @binding(12) var half_gaussians: texture_2d_array<f32>;

@compute @workgroup_size(8, 8)
fn weighted_sum(@builtin(global_invocation_id) id: vec3<u32>) {
    let dims = vec2<i32>(textureDimensions(gaussians));
    let p = vec2<i32>(id.xy);
    if (p.x >= dims.x || p.y >= dims.y) {
        return;
    }
    var total = vec3<f32>(0.0);
    var a = 0.0;
    let first_half = weights.count.y;
    let uv = (vec2<f32>(p) + 0.5) / vec2<f32>(dims);
    for (var i = 0u; i < weights.count.x; i++) {
        var g: vec4<f32>;
        if (i < first_half) {
            g = textureLoad(gaussians, p, i32(i), 0);
        } else {
            g = textureSampleLevel(half_gaussians, src_sampler, uv, i32(i - first_half), 0.0);
        }
        if (g.a > 1e-6) {
            total += weights.w[i].rgb * g.rgb / g.a;
        }
        a = max(a, g.a);
    }
    textureStore(sum_out, p, vec4<f32>(total, a));
}
