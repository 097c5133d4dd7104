// Final pass, in screen space: diffuse = Σ wᵢ·Gaussianᵢ(atlas uv) · albedo^(1-mix) ·
// (1 - rho_s·(1 - rho_dt(N·V))), plus KSK specular per light. Primitives without an atlas
// (atlas_uv < 0) and --no-sss get the unscattered irradiance computed here instead.

struct Material {
    base_color: vec4<f32>,
    maps: vec4<f32>,
}
@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var albedo_map: texture_2d<f32>;
@group(1) @binding(2) var normal_map: texture_2d<f32>;
@group(1) @binding(3) var specular_map: texture_2d<f32>;
@group(1) @binding(4) var material_sampler: sampler;

@group(2) @binding(0) var gaussians: texture_2d_array<f32>;

struct VsOut {
    // Invariant: the depth pre-pass and the shading pass must compute the same depth.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv: vec2<f32>,
    @location(4) atlas_uv: vec2<f32>,
}

@vertex
fn vs_main(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv: vec2<f32>,
    @location(4) atlas_uv: vec2<f32>,
) -> VsOut {
    var o: VsOut;
    o.clip = frame.view_proj * vec4<f32>(position, 1.0);
    o.world = position;
    o.normal = normal;
    o.tangent = tangent;
    o.uv = uv;
    o.atlas_uv = atlas_uv;
    return o;
}

fn scattered_irradiance(uv: vec2<f32>) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    let count = u32(frame.params1.y);
    for (var i = 0u; i < count; i++) {
        let g = textureSampleLevel(gaussians, linear_sampler, uv, i32(i), 0.0);
        if (g.a > 1e-4) {
            sum += frame.gaussians[i].rgb * g.rgb / g.a;
        }
    }
    return sum;
}

// Light that crossed the object: a 3D Gaussian factors, G(v, √(r² + d²)) = G(v, r)·exp(−d²/2v),
// so Σ wᵢ·exp(−d²/(2vᵢ))·Gaussianᵢ at the entry point (variances and d in mm).
fn transmitted_irradiance(c: Crossing) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    if (c.thickness_mm < 0.0) {
        return sum;
    }
    let count = u32(frame.params1.y);
    let d2 = c.thickness_mm * c.thickness_mm;
    for (var i = 0u; i < count; i++) {
        let g = textureSampleLevel(gaussians, linear_sampler, c.entry_uv, i32(i), 0.0);
        if (g.a > 1e-4) {
            sum += frame.gaussians[i].rgb * exp(-d2 / (2.0 * frame.gaussians[i].a)) * g.rgb / g.a;
        }
    }
    return sum * c.weight;
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n_geo = normalize(in.normal);
    if (!front) {
        n_geo = -n_geo;
    }
    var n = n_geo;
    if (material.maps.y > 0.5) {
        let t = normalize(in.tangent.xyz - n_geo * dot(n_geo, in.tangent.xyz));
        let b = in.tangent.w * cross(n_geo, t);
        let s = textureSample(normal_map, material_sampler, in.uv).xyz * 2.0 - 1.0;
        n = normalize(t * s.x - b * s.y + n_geo * s.z);
    }
    var albedo = material.base_color.rgb;
    if (material.maps.x > 0.5) {
        albedo *= textureSample(albedo_map, material_sampler, in.uv).rgb;
    }
    var rho_s = frame.params0.z;
    if (material.maps.z > 0.5) {
        rho_s *= textureSample(specular_map, material_sampler, in.uv).r * material.maps.w;
    }
    let v = normalize(frame.eye.xyz - in.world);
    let mix_ = frame.params0.x;
    let m = frame.params0.y;
    let lookup = in.world + n_geo * (0.5 / frame.eye.w);

    var irradiance: vec3<f32>;
    var transmitted = vec3<f32>(0.0);
    var crossing: Crossing;
    crossing.thickness_mm = -1.0;
    let scatter = frame.flags.x != 0u && in.atlas_uv.x >= 0.0;
    if (scatter) {
        let post = pow(max(albedo, vec3<f32>(0.0)), vec3<f32>(1.0 - mix_));
        if (frame.flags.z != 0u) {
            crossing = thinnest_crossing(in.world, n_geo);
            transmitted = transmitted_irradiance(crossing) * post;
        }
        irradiance = scattered_irradiance(in.atlas_uv) * post + transmitted;
    } else {
        irradiance = incident_diffuse(in.world, lookup, n, n_geo, rho_s) * albedo;
    }
    var diffuse = irradiance;
    var specular = vec3<f32>(0.0);
    if (frame.flags.y != 0u) {
        diffuse *= diffuse_transmittance(dot(n, v), m, rho_s);
        specular = specular_radiance(in.world, lookup, n, n_geo, v, rho_s);
    }
    var out = diffuse + specular;
    if (frame.flags.w == 1u) {
        out = diffuse;
    } else if (frame.flags.w == 2u) {
        out = specular;
    } else if (frame.flags.w == 3u) {
        out = vec3<f32>(max(crossing.thickness_mm, 0.0) * 0.1);
    } else if (frame.flags.w == 4u) {
        out = transmitted;
    }
    return vec4<f32>(out, 1.0);
}
