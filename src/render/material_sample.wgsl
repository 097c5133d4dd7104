// The material maps read where the rasteriser shades: filtered by the implicit screen derivatives
// of the UV (composite.wgsl's fragment entries). visibility.wgsl defines the same function for
// its compute shading, with the derivatives it computes itself.
fn material_sample(t: texture_2d<f32>, p: SurfacePoint) -> vec4<f32> {
    return textureSample(t, material_sampler, p.uv);
}
