// The blur kernel of both Gaussian chains (texture space and screen space), as
// skin::kernel::BlurKernel::exact: integer taps j out to a radius of 4σ (at least 1, at most
// MAX_RADIUS), the sampled Gaussian g_j = exp(−j²/2σ²) reweighted by (1 + c(j² − V)) so that the
// variance is σ² exactly while the weights stay positive (a plain sampled Gaussian is too narrow
// when σ is about a texel or less). A blur takes the three-tap form when the radius is 1, else
// starts from the centre tap (kernel_start), adds the taps −j and +j together, j = 1, 2, … in
// that order (kernel_pair: they share g_j and j², so a pair costs one tap's multiply-adds), and
// combines the sums once (kernel_result). g_j is kept by the recurrence
// g_{j+1} = g_j·exp(−(2j+1)/2σ²) (two multiplications a pair, no exp); the moments are summed
// from the same g_j, so rounding in the recurrence leaves the kernel normalised and its variance
// exact.

override MAX_RADIUS: i32 = 256;

// The layers the kernels store are Rgba16Float: their values are rounded to the nearest
// half-precision value first (`stored`). The store's own conversion rounds toward zero on the
// adapters measured (lavapipe, the H200: every store lost up to an f16 unit in the last place,
// 0.1–0.4% of the energy by the sixth Gaussian, docs/PERFORMANCE.md); a value already
// representable is stored exactly whatever the conversion does.

// x rounded to 10 fraction bits, to nearest, ties to even, in integer arithmetic on its bits (an
// add-and-subtract could be folded away by the compiler). Below f16's smallest normal (2⁻¹⁴) and
// for infinities and NaN, x as it is.
fn round_to_half(x: f32) -> f32 {
    let bits = bitcast<u32>(x);
    let exponent = (bits >> 23u) & 0xffu;
    if (exponent < 113u || exponent == 255u) {
        return x;
    }
    let rounded = bits + 0xfffu + ((bits >> 13u) & 1u);
    return bitcast<f32>(rounded & 0xffffe000u);
}

fn stored(v: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(round_to_half(v.x), round_to_half(v.y), round_to_half(v.z), round_to_half(v.w));
}

fn kernel_radius(sigma: f32) -> i32 {
    return min(max(1, i32(ceil(4.0 * sigma))), MAX_RADIUS);
}

// Three taps [σ²/2, 1 − σ², σ²/2]: variance σ² exactly (radius 1).
fn three_tap_blur(f_minus: vec4<f32>, f_zero: vec4<f32>, f_plus: vec4<f32>, sigma: f32) -> vec4<f32> {
    return f_zero + 0.5 * sigma * sigma * (f_minus - 2.0 * f_zero + f_plus);
}

struct KernelSums {
    // The centre tap f_0; Σ g_j (f_j − f_0) over all taps, and Σ g_j j² (f_j − f_0): the weights
    // sum to one, so the blur is f_0 plus the weighted differences, exactly f_0 where the taps
    // equal it (a flat region keeps its value to the bit, whatever rounding the stores do).
    centre: vec4<f32>,
    acc0: vec4<f32>,
    acc2: vec4<f32>,
    // Σ g_j, Σ g_j j², Σ g_j j⁴ over the taps j ≥ 1 (the kernel is symmetric; the centre's g_0 = 1).
    s0: f32,
    m2: f32,
    m4: f32,
    // g_j of the next pair, g_{j+1}/g_j, and the factor that ratio changes by from pair to pair.
    g: f32,
    ratio: f32,
    ratio_step: f32,
}

// The centre tap f_zero taken; ready for the pairs j = 1 ... radius, in that order.
fn kernel_start(sigma: f32, f_zero: vec4<f32>) -> KernelSums {
    var k: KernelSums;
    k.centre = f_zero;
    k.acc0 = vec4<f32>(0.0);
    k.acc2 = vec4<f32>(0.0);
    k.s0 = 0.0;
    k.m2 = 0.0;
    k.m4 = 0.0;
    let a = 0.5 / (sigma * sigma);
    k.g = exp(-a);
    k.ratio = exp(-3.0 * a);
    k.ratio_step = exp(-2.0 * a);
    return k;
}

// The weight g_j of pair j (in order j = 1, 2, …) added to the moments, and the recurrence
// stepped to pair j + 1.
fn kernel_moments(k: ptr<function, KernelSums>, j: i32) -> f32 {
    let j2 = f32(j * j);
    let g = (*k).g;
    (*k).s0 += g;
    (*k).m2 += g * j2;
    (*k).m4 += g * j2 * j2;
    (*k).g = g * (*k).ratio;
    (*k).ratio *= (*k).ratio_step;
    return g;
}

// Taps −j and +j: f_pair = f(−j) + f(+j).
fn kernel_pair(k: ptr<function, KernelSums>, j: i32, f_pair: vec4<f32>) {
    let g = kernel_moments(k, j);
    let d = f_pair - 2.0 * (*k).centre;
    (*k).acc0 += g * d;
    (*k).acc2 += (g * f32(j * j)) * d;
}

// The normalisation and the variance correction c of the kernel whose sums are `k`: tap j's
// weight is g_j (1 + c(j² − V)) / s0, and the blur f_0 + ((1 − c·V)·acc0 + c·acc2) / s0
// (kernel_result).
// Where the radius was clamped the truncated Gaussian is far from σ²; the correction would turn
// weights negative, so the plain normalised Gaussian is used there.
struct KernelWeights {
    // 1 / Σ g_j over all taps, the kernel's uncorrected variance V, and c.
    inv_s0: f32,
    v: f32,
    c: f32,
}

fn kernel_weights(k: KernelSums, sigma: f32, radius: i32) -> KernelWeights {
    let s0 = 1.0 + 2.0 * k.s0;
    let v = 2.0 * k.m2 / s0;
    let m4 = 2.0 * k.m4 / s0;
    let v_target = sigma * sigma;
    let c = select((v_target - v) / max(m4 - v * v, 1e-12), 0.0, radius >= MAX_RADIUS);
    return KernelWeights(1.0 / s0, v, c);
}

fn kernel_result(k: KernelSums, sigma: f32, radius: i32) -> vec4<f32> {
    let w = kernel_weights(k, sigma, radius);
    return k.centre + ((1.0 - w.c * w.v) * k.acc0 + w.c * k.acc2) * w.inv_s0;
}
