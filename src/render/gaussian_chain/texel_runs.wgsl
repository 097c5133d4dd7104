// blur_runs.wgsl over the chain's texture layers (gaussian_chain.wgsl's bindings: src, the
// stretch level, dst).
fn run_dims() -> vec2<i32> {
    return vec2<i32>(textureDimensions(src));
}

fn run_tap(p: vec2<i32>) -> vec4<f32> {
    return textureLoad(src, p, 0);
}

fn run_sigma(p: vec2<i32>, horizontal: bool) -> f32 {
    return sigma_at(p, horizontal);
}

fn run_put(p: vec2<i32>, v: vec4<f32>) {
    textureStore(dst, p, stored(v));
}
