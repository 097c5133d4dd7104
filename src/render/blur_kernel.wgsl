// The blur kernel of both Gaussian chains (texture space and screen space), as
// skin::kernel::BlurKernel::exact: integer taps j out to a radius of 4σ (at least 1, at most
// MAX_RADIUS), the sampled Gaussian g_j = exp(−j²/2σ²) reweighted by (1 + c(j² − V)) so that the
// variance is σ² exactly while the weights stay positive (a plain sampled Gaussian is too narrow
// when σ is about a texel or less). A blur takes the three-tap form when the radius is 1, else
// adds its taps one by one (kernel_tap: Σg·f and Σg·j²·f with the moments) and combines them once
// (kernel_result). The taps come in order from −radius to radius, so g_j is kept by the
// recurrence g_{j+1} = g_j·exp(−(2j+1)/2σ²) (two multiplications a tap, no exp); the moments are
// summed from the same g_j, so rounding in the recurrence leaves the kernel normalised and its
// variance exact.

override MAX_RADIUS: i32 = 256;

fn kernel_radius(sigma: f32) -> i32 {
    return min(max(1, i32(ceil(4.0 * sigma))), MAX_RADIUS);
}

// Three taps [σ²/2, 1 − σ², σ²/2]: variance σ² exactly (radius 1).
fn three_tap_blur(f_minus: vec4<f32>, f_zero: vec4<f32>, f_plus: vec4<f32>, sigma: f32) -> vec4<f32> {
    return f_zero + 0.5 * sigma * sigma * (f_minus - 2.0 * f_zero + f_plus);
}

struct KernelSums {
    acc0: vec4<f32>,
    acc2: vec4<f32>,
    s0: f32,
    m2: f32,
    m4: f32,
    // g_j of the next tap, g_{j+1}/g_j, and the factor that ratio changes by from tap to tap.
    g: f32,
    ratio: f32,
    ratio_step: f32,
}

// Ready for the taps j = −radius ... radius, in that order.
fn kernel_start(sigma: f32, radius: i32) -> KernelSums {
    var k: KernelSums;
    k.acc0 = vec4<f32>(0.0);
    k.acc2 = vec4<f32>(0.0);
    k.s0 = 0.0;
    k.m2 = 0.0;
    k.m4 = 0.0;
    let a = 0.5 / (sigma * sigma);
    let r = f32(radius);
    k.g = exp(-r * r * a);
    k.ratio = exp((2.0 * r - 1.0) * a);
    k.ratio_step = exp(-2.0 * a);
    return k;
}

fn kernel_tap(k: ptr<function, KernelSums>, j: i32, f: vec4<f32>) {
    let j2 = f32(j * j);
    let g = (*k).g;
    (*k).acc0 += g * f;
    (*k).acc2 += (g * j2) * f;
    (*k).s0 += g;
    (*k).m2 += g * j2;
    (*k).m4 += g * j2 * j2;
    (*k).g = g * (*k).ratio;
    (*k).ratio *= (*k).ratio_step;
}

// Where the radius was clamped the truncated Gaussian is far from σ²; the correction would turn
// weights negative, so the plain normalised Gaussian is used there.
fn kernel_result(k: KernelSums, sigma: f32, radius: i32) -> vec4<f32> {
    let v_target = sigma * sigma;
    let v = k.m2 / k.s0;
    let c = select((v_target - v) / max(k.m4 / k.s0 - v * v, 1e-12), 0.0, radius >= MAX_RADIUS);
    return ((1.0 - c * v) * k.acc0 + c * k.acc2) / k.s0;
}
