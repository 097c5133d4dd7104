// The chain's blur four texels at a time along its direction (BlurTaps::Runs): an invocation
// blurs the run c, c + 1, c + 2, c + 3, each texel with its own width, and reads every tap once
// for all four. At pair j texel c + k takes f(c + k − j) + f(c + k + j): the taps below the run
// (l0..l3 = f(c − j) .. f(c + 3 − j)) and above it (h0..h3 = f(c + j) .. f(c + 3 + j)) slide by
// one texel a pair, two loads for four texels' pairs instead of eight. Each texel's sums take
// its pairs in the order `blur` takes them, so the results are `blur`'s.
// The module defines where the layer is kept: run_dims (its size), run_tap (the texel at p),
// run_sigma (the width at p) and run_put (the result at p).

const RUN: i32 = 4;

// The texel t along the axis from p0, clamped at the layer's edges (as `blur` clamps).
fn run_at(p0: vec2<i32>, axis: vec2<i32>, t: i32, limit: vec2<i32>) -> vec4<f32> {
    return run_tap(clamp(p0 + axis * t, vec2<i32>(0), limit));
}

// The radius a texel's pairs run to: none where it is copied (no width) or takes three taps.
fn run_pairs(sigma: f32) -> i32 {
    let radius = kernel_radius(sigma);
    return select(0, radius, sigma >= 1e-3 && radius > 1);
}

// A texel's result, as `blur` makes it: its own value where it has no width, three taps at a
// radius of one, else its sums.
fn run_result(k: KernelSums, sigma: f32, three: vec4<f32>) -> vec4<f32> {
    if (sigma < 1e-3) {
        return k.centre;
    }
    let radius = kernel_radius(sigma);
    if (radius == 1) {
        return three;
    }
    return kernel_result(k, sigma, radius);
}

@compute @workgroup_size(8, 8)
fn blur_runs(@builtin(global_invocation_id) id: vec3<u32>) {
    let dims = run_dims();
    let horizontal = step.params.y < 0.5;
    let axis = select(vec2<i32>(0, 1), vec2<i32>(1, 0), horizontal);
    let p0 = vec2<i32>(id.xy) * select(vec2<i32>(1, RUN), vec2<i32>(RUN, 1), horizontal);
    if (any(p0 >= dims)) {
        return;
    }
    let limit = dims - 1;
    // A run past the layer's end (a side that is not a multiple of four) computes its last
    // texels on the edge's and stores none of them.
    let p1 = min(p0 + axis, limit);
    let p2 = min(p0 + 2 * axis, limit);
    let p3 = min(p0 + 3 * axis, limit);
    let sigma = vec4<f32>(
        run_sigma(p0, horizontal),
        run_sigma(p1, horizontal),
        run_sigma(p2, horizontal),
        run_sigma(p3, horizontal),
    );
    let c0 = run_tap(p0);
    let c1 = run_tap(p1);
    let c2 = run_tap(p2);
    let c3 = run_tap(p3);
    // The window at j = 1.
    var l0 = run_at(p0, axis, -1, limit);
    var l1 = c0;
    var l2 = c1;
    var l3 = c2;
    var h0 = c1;
    var h1 = c2;
    var h2 = c3;
    var h3 = run_at(p0, axis, 4, limit);
    let three0 = three_tap_blur(l0, c0, h0, sigma.x);
    let three1 = three_tap_blur(l1, c1, h1, sigma.y);
    let three2 = three_tap_blur(l2, c2, h2, sigma.z);
    let three3 = three_tap_blur(l3, c3, h3, sigma.w);
    var k0 = kernel_start(sigma.x, c0);
    var k1 = kernel_start(sigma.y, c1);
    var k2 = kernel_start(sigma.z, c2);
    var k3 = kernel_start(sigma.w, c3);
    let r = vec4<i32>(run_pairs(sigma.x), run_pairs(sigma.y), run_pairs(sigma.z), run_pairs(sigma.w));
    let widest = max(max(r.x, r.y), max(r.z, r.w));
    for (var j = 1; j <= widest; j++) {
        if (j <= r.x) {
            kernel_pair(&k0, j, l0 + h0);
        }
        if (j <= r.y) {
            kernel_pair(&k1, j, l1 + h1);
        }
        if (j <= r.z) {
            kernel_pair(&k2, j, l2 + h2);
        }
        if (j <= r.w) {
            kernel_pair(&k3, j, l3 + h3);
        }
        l3 = l2;
        l2 = l1;
        l1 = l0;
        l0 = run_at(p0, axis, -(j + 1), limit);
        h0 = h1;
        h1 = h2;
        h2 = h3;
        h3 = run_at(p0, axis, 4 + j, limit);
    }
    run_put(p0, run_result(k0, sigma.x, three0));
    if (all(p0 + axis <= limit)) {
        run_put(p1, run_result(k1, sigma.y, three1));
    }
    if (all(p0 + 2 * axis <= limit)) {
        run_put(p2, run_result(k2, sigma.z, three2));
    }
    if (all(p0 + 3 * axis <= limit)) {
        run_put(p3, run_result(k3, sigma.w, three3));
    }
}
