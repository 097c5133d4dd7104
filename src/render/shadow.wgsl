// Shadow maps that are also translucent shadow maps: per light, the depth of the surface nearest
// the light and, in a colour layer, where that surface is: its atlas UV (where the light enters
// the skin) and its distance from the light along the ray, in model units. A point facing away
// from the light finds its thickness as its own distance minus the entry's (times mm per unit).

struct ShadowUniform {
    view_proj: mat4x4<f32>,
    // xyz: unit direction toward a directional light, or a spot light's position; w: 0 / 1
    light: vec4<f32>,
}
@group(0) @binding(0) var<uniform> shadow: ShadowUniform;

struct VsOut {
    // Invariant: the depth-only pass and the translucent-shadow pass must compute the same depth.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) atlas_uv: vec2<f32>,
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(4) atlas_uv: vec2<f32>) -> VsOut {
    var o: VsOut;
    o.clip = shadow.view_proj * vec4<f32>(position, 1.0);
    o.world = position;
    o.atlas_uv = atlas_uv;
    return o;
}

// Distance from the light along its ray, model units (for a directional light, from the plane
// through the origin facing it).
fn light_distance(light: vec4<f32>, p: vec3<f32>) -> f32 {
    if (light.w < 0.5) {
        return -dot(p, light.xyz);
    }
    return length(p - light.xyz);
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    return vec4<f32>(in.atlas_uv, light_distance(shadow.light, in.world), 1.0);
}
