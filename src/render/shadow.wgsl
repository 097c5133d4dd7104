// Shadow maps: depth seen from each light. (Translucent shadow maps add the entry UV here.)

struct ShadowUniform {
    view_proj: mat4x4<f32>,
}
@group(0) @binding(0) var<uniform> shadow: ShadowUniform;

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return shadow.view_proj * vec4<f32>(position, 1.0);
}
