// Shared by every pass of the skin renderer: the frame uniform, lights with shadows, the
// Kelemen/Szirmay-Kalos specular with its lookup tables. Units: positions in world units (the
// instance's transform takes the model there), profile variances in mm² (eye.w converts: mm per
// world unit).

const MAX_LIGHTS: u32 = 4u;
const MAX_GAUSSIANS: u32 = 8u;
const PI: f32 = 3.14159265358979;
const F0_SKIN: f32 = 0.028;

struct Light {
    // x: kind (0 directional, 1 spot); y: shadow layer (< 0: no shadow); z: cos(half cone); w: reference distance
    kind: vec4<f32>,
    // directional: xyz = unit direction toward the light; spot: xyz = position
    dir_pos: vec4<f32>,
    // spot: unit axis from the light toward its target; directional: w = 1 for a source taken out
    // of the environment (it adds to the diffuse only: the prefiltered panorama holds its specular)
    axis: vec4<f32>,
    // rgb: colour × intensity (irradiance at normal incidence)
    radiance: vec4<f32>,
    view_proj: mat4x4<f32>,
}

struct Frame {
    view_proj: mat4x4<f32>,
    // Clip space back to the world, for the background's view rays.
    inv_view_proj: mat4x4<f32>,
    // The instance: model units to world (rotation, uniform scale, translation), and its rotation
    // alone (for normals and tangents).
    model: mat4x4<f32>,
    model_rotation: mat4x4<f32>,
    // xyz: camera position; w: mm per world unit
    eye: vec4<f32>,
    // The environment's diffuse light (ibl::sh): irradiance at normal n is Σ env_irradiance[i]·Yᵢ(n),
    // and Σ env_specular_share[i]·Yᵢ(n) is the part of it that the specular layer reflects (per
    // unit ρs). Without an environment: the hemisphere ambient, with no share and no occlusion.
    env_irradiance: array<vec4<f32>, 9>,
    env_specular_share: array<vec4<f32>, 9>,
    // x: 1 = an environment (occluded diffuse, specular reflection from env_specular), 0 = the
    // hemisphere ambient only; y: the prefiltered layer for the roughness (fractional); z: the
    // environment's rotation about +Y (radians); w: its intensity (for the specular).
    env: vec4<f32>,
    // rgb: the background colour; w: 1 = show the environment behind the model instead.
    background: vec4<f32>,
    // x: mix, y: roughness m, z: rho_s, w: exposure
    params0: vec4<f32>,
    // x: atlas size, y: gaussian count, z: light count, w: shadow map size
    params1: vec4<f32>,
    // x: sss on, y: specular on, z: tsm on, w: output (0 full, 1 diffuse, 2 specular, 3 thickness)
    flags: vec4<u32>,
    // rgb: weight per channel; a: variance (mm²)
    gaussians: array<vec4<f32>, 8>,
    lights: array<Light, 4>,
}

// A model-space position, normal or tangent direction in the world.
fn world_position(p: vec3<f32>) -> vec3<f32> {
    return (frame.model * vec4<f32>(p, 1.0)).xyz;
}
fn world_direction(d: vec3<f32>) -> vec3<f32> {
    return (frame.model_rotation * vec4<f32>(d, 0.0)).xyz;
}

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var shadow_maps: texture_depth_2d_array;
@group(0) @binding(2) var shadow_sampler: sampler_comparison;
@group(0) @binding(3) var beckmann_lut: texture_2d<f32>;
@group(0) @binding(4) var rho_dt_lut: texture_2d<f32>;
@group(0) @binding(5) var linear_sampler: sampler;
// Translucent shadow maps: per light layer, where the light enters: x = atlas UV as
// pack2x16unorm (0xffffffff: no entry), y = f32 bits of its distance from the light (world units).
@group(0) @binding(6) var tsm_maps: texture_2d_array<u32>;
// The environment prefiltered by the Beckmann lobe (ibl::prefilter), one equirectangular layer per
// roughness level; its sampler repeats along u.
@group(0) @binding(7) var env_specular: texture_2d_array<f32>;
@group(0) @binding(8) var env_sampler: sampler;
// The environment itself (at most 2048 wide), for the background.
@group(0) @binding(9) var env_panorama: texture_2d<f32>;

// Bilinear lookup in a float table whose columns are x = i/(W-1) and rows m = (j+1)/H
// (the grid of skin::lut); float tables are not filterable everywhere, so filter by hand.
fn lut_lookup(t: texture_2d<f32>, x: f32, m: f32) -> f32 {
    let dims = vec2<f32>(textureDimensions(t));
    let p = vec2<f32>(clamp(x, 0.0, 1.0) * (dims.x - 1.0), clamp(m * dims.y - 1.0, 0.0, dims.y - 1.0));
    let p0 = floor(p);
    let f = p - p0;
    let i0 = vec2<i32>(p0);
    let imax = vec2<i32>(dims) - 1;
    let i1 = min(i0 + 1, imax);
    let a = textureLoad(t, i0, 0).r;
    let b = textureLoad(t, vec2<i32>(i1.x, i0.y), 0).r;
    let c = textureLoad(t, vec2<i32>(i0.x, i1.y), 0).r;
    let d = textureLoad(t, i1, 0).r;
    return mix(mix(a, b, f.x), mix(c, d, f.x), f.y);
}

fn fresnel_schlick(h_dot_v: f32) -> f32 {
    let b = 1.0 - h_dot_v;
    let b2 = b * b;
    return F0_SKIN + (1.0 - F0_SKIN) * b2 * b2 * b;
}

// KSK BRDF with rho_s = 1: P(h)·F(H·V) / |L + V|².
fn ksk_brdf(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, m: f32) -> f32 {
    let h_un = l + v;
    let hh = dot(h_un, h_un);
    if (hh < 1e-8) {
        return 0.0;
    }
    let h = h_un * inverseSqrt(hh);
    let n_dot_h = max(dot(n, h), 0.0);
    let p = lut_lookup(beckmann_lut, n_dot_h, m);
    let f = fresnel_schlick(max(dot(h, v), 0.0));
    return max(p * f / hh, 0.0);
}

// What the surface reflection leaves for the diffuse term: 1 - rho_s·(1 - rho_dt).
fn diffuse_transmittance(cos_theta: f32, m: f32, rho_s: f32) -> f32 {
    let t = lut_lookup(rho_dt_lut, max(cos_theta, 0.0), m);
    return 1.0 - rho_s * (1.0 - t);
}

struct LightSample {
    l: vec3<f32>,        // unit direction toward the light
    irradiance: vec3<f32>, // at normal incidence, spot falloff included, shadow not
}

fn light_sample(i: u32, pos: vec3<f32>) -> LightSample {
    let light = frame.lights[i];
    var s: LightSample;
    if (light.kind.x < 0.5) {
        s.l = light.dir_pos.xyz;
        s.irradiance = light.radiance.rgb;
    } else {
        let d = light.dir_pos.xyz - pos;
        let dist2 = max(dot(d, d), 1e-12);
        s.l = d * inverseSqrt(dist2);
        let cos_axis = dot(-s.l, light.axis.xyz);
        // Smooth edge over the outer 10% of the cone's cosine range.
        let edge = smoothstep(light.kind.z, mix(light.kind.z, 1.0, 0.1), cos_axis);
        let ref_d = light.kind.w;
        s.irradiance = light.radiance.rgb * edge * (ref_d * ref_d / dist2);
    }
    return s;
}

// Shadow-map coordinates of a world position for light i: xy in [0,1], z depth.
fn shadow_coord(i: u32, pos: vec3<f32>) -> vec3<f32> {
    let clip = frame.lights[i].view_proj * vec4<f32>(pos, 1.0);
    let ndc = clip.xyz / clip.w;
    return vec3<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5, ndc.z);
}

// Percentage-closer filtering: 4×4 bilinear comparisons (a 5×5 texel footprint).
fn shadow_visibility(i: u32, pos: vec3<f32>, n_geo: vec3<f32>) -> f32 {
    let layer = frame.lights[i].kind.y;
    if (layer < 0.0) {
        return 1.0;
    }
    let texel = 1.0 / frame.params1.w;
    let c = shadow_coord(i, pos);
    if (c.x < 0.0 || c.x > 1.0 || c.y < 0.0 || c.y > 1.0 || c.z > 1.0) {
        return 1.0;
    }
    var sum = 0.0;
    for (var y = -1.5; y <= 1.5; y += 1.0) {
        for (var x = -1.5; x <= 1.5; x += 1.0) {
            sum += textureSampleCompareLevel(shadow_maps, shadow_sampler, c.xy + vec2<f32>(x, y) * texel, i32(layer), c.z);
        }
    }
    return sum / 16.0;
}

// Distance of p from light i along its ray, world units (as the shadow pass stores it).
fn light_distance(i: u32, p: vec3<f32>) -> f32 {
    let light = frame.lights[i];
    if (light.kind.x < 0.5) {
        return -dot(p, light.dir_pos.xyz);
    }
    return length(p - light.dir_pos.xyz);
}

// Where light reaches a point from behind: the thickness crossed (mm) and the atlas UV where it
// entered, for the thinnest crossing over the lights that cast shadows and face away from the
// point (N·L < 0). thickness < 0: no light comes through.
struct Crossing {
    thickness_mm: f32,
    entry_uv: vec2<f32>,
    // Fades the transmitted light in from the terminator (N·L = 0), where the entry point is the
    // point itself and the ordinary diffusion already holds its light, to N·L ≤ −0.3.
    weight: f32,
}

fn thinnest_crossing(pos: vec3<f32>, n_geo: vec3<f32>) -> Crossing {
    var best: Crossing;
    best.thickness_mm = -1.0;
    let count = u32(frame.params1.z);
    let size = i32(frame.params1.w);
    for (var i = 0u; i < count; i++) {
        let layer = frame.lights[i].kind.y;
        if (layer < 0.0) {
            continue;
        }
        let s = light_sample(i, pos);
        let n_dot_l = dot(n_geo, s.l);
        if (n_dot_l > 0.0 || max(s.irradiance.r, max(s.irradiance.g, s.irradiance.b)) <= 0.0) {
            continue;
        }
        let c = shadow_coord(i, pos);
        if (c.x < 0.0 || c.x >= 1.0 || c.y < 0.0 || c.y >= 1.0) {
            continue;
        }
        let texel = clamp(vec2<i32>(c.xy * f32(size)), vec2<i32>(0), vec2<i32>(size - 1));
        let entry = textureLoad(tsm_maps, texel, i32(layer), 0).xy;
        if (entry.x == 0xffffffffu) {
            continue;
        }
        let d = max(light_distance(i, pos) - bitcast<f32>(entry.y), 0.0) * frame.eye.w;
        if (best.thickness_mm < 0.0 || d < best.thickness_mm) {
            best.thickness_mm = d;
            best.entry_uv = unpack2x16unorm(entry.x);
            best.weight = smoothstep(0.0, 0.3, -n_dot_l);
        }
    }
    return best;
}

// Real spherical harmonics to order 2 (y up), in the order of ibl::sh::basis.
fn sh_basis(n: vec3<f32>) -> array<f32, 9> {
    return array<f32, 9>(
        0.2820948,
        0.4886025 * n.y,
        0.4886025 * n.z,
        0.4886025 * n.x,
        1.0925484 * n.x * n.y,
        1.0925484 * n.y * n.z,
        0.3153916 * (3.0 * n.z * n.z - 1.0),
        1.0925484 * n.x * n.z,
        0.5462742 * (n.x * n.x - n.y * n.y),
    );
}

// The environment's light entering the skin at normal n: its irradiance less what the specular
// layer reflects (per direction, through the SH kernel of ibl::sh), times the occlusion.
fn environment_diffuse(n: vec3<f32>, rho_s: f32, occlusion: f32) -> vec3<f32> {
    let y = sh_basis(n);
    var e = vec3<f32>(0.0);
    var share = vec3<f32>(0.0);
    for (var i = 0u; i < 9u; i++) {
        e += frame.env_irradiance[i].rgb * y[i];
        share += frame.env_specular_share[i].rgb * y[i];
    }
    if (frame.flags.y != 0u) {
        e -= rho_s * share;
    }
    let visible = select(1.0, occlusion, frame.env.x > 0.5);
    return max(e, vec3<f32>(0.0)) * visible;
}

// Panorama coordinates of a world direction (scene::environment): u = ½ + atan2(x, −z)/2π,
// v = θ/π from +Y, after undoing the environment's rotation.
fn environment_uv(d_world: vec3<f32>) -> vec2<f32> {
    let c = cos(frame.env.z);
    let s = sin(frame.env.z);
    // Rotation by −angle about +Y.
    let d = vec3<f32>(c * d_world.x - s * d_world.z, d_world.y, s * d_world.x + c * d_world.z);
    let u = 0.5 + atan2(d.x, -d.z) / (2.0 * PI);
    let v = acos(clamp(d.y, -1.0, 1.0)) / PI;
    return vec2<f32>(u, v);
}

// Specular occlusion from ambient occlusion (Lagarde and de Rousiers 2014).
fn specular_occlusion(n_dot_v: f32, occlusion: f32, m: f32) -> f32 {
    return clamp(pow(n_dot_v + occlusion, exp2(-16.0 * m - 1.0)) - 1.0 + occlusion, 0.0, 1.0);
}

// The environment's specular reflection: ρs · a(N·V, m) · L̄(R, m), a = 1 − ρdt the KSK lobe's
// directional albedo and L̄ the prefiltered environment along the reflected direction (split sum).
fn environment_specular(n: vec3<f32>, v: vec3<f32>, rho_s: f32, occlusion: f32) -> vec3<f32> {
    if (frame.env.x < 0.5 || frame.flags.y == 0u) {
        return vec3<f32>(0.0);
    }
    let m = frame.params0.y;
    let n_dot_v = max(dot(n, v), 0.0);
    let r = reflect(-v, n);
    let uv = environment_uv(r);
    let layers = i32(textureNumLayers(env_specular));
    let l0 = i32(floor(frame.env.y));
    let t = frame.env.y - f32(l0);
    let a = textureSampleLevel(env_specular, env_sampler, uv, clamp(l0, 0, layers - 1), 0.0).rgb;
    let b = textureSampleLevel(env_specular, env_sampler, uv, clamp(l0 + 1, 0, layers - 1), 0.0).rgb;
    let radiance = mix(a, b, t) * frame.env.w;
    let albedo = 1.0 - lut_lookup(rho_dt_lut, n_dot_v, m);
    return radiance * (rho_s * albedo * specular_occlusion(n_dot_v, occlusion, m));
}

// What the lights give a point, with one shadow lookup per light for both parts:
// diffuse: the light entering the skin, Σ E·vis·(N·L)·(1 - rho_s·(1 - rho_dt(N·L)));
// specular: Σ E·vis·(N·L)·rho_s·KSK. `parts` picks them (DIFFUSE_PART | SPECULAR_PART); the
// specular needs the specular switch on too. `pos_offset` is the shadow-lookup position (pushed
// along the geometric normal against acne); `n_geo` is the triangle's own normal.
const DIFFUSE_PART: u32 = 1u;
const SPECULAR_PART: u32 = 2u;

struct DirectLight {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
}

fn direct_light(pos: vec3<f32>, pos_offset: vec3<f32>, n: vec3<f32>, n_geo: vec3<f32>, v: vec3<f32>, rho_s: f32, parts: u32) -> DirectLight {
    var out: DirectLight;
    out.diffuse = vec3<f32>(0.0);
    out.specular = vec3<f32>(0.0);
    let m = frame.params0.y;
    let specular_on = frame.flags.y != 0u;
    let want_diffuse = (parts & DIFFUSE_PART) != 0u;
    let want_specular = (parts & SPECULAR_PART) != 0u && specular_on;
    let count = u32(frame.params1.z);
    for (var i = 0u; i < count; i++) {
        let s = light_sample(i, pos);
        let n_dot_l = dot(n, s.l);
        // Below the triangle's own plane the surface itself is in the way, though an
        // interpolated or normal-mapped shading normal may still lean toward the light (the
        // underside of a bust, the rims of nostrils): rays find it dark, and the shadow map,
        // looked up from a point pushed out of the surface, would let the light in.
        if (n_dot_l <= 0.0 || dot(n_geo, s.l) <= 0.0) {
            continue;
        }
        let lit = s.irradiance * (shadow_visibility(i, pos_offset, n_geo) * n_dot_l);
        if (want_diffuse) {
            var t = 1.0;
            if (specular_on) {
                t = diffuse_transmittance(n_dot_l, m, rho_s);
            }
            out.diffuse += lit * t;
        }
        if (want_specular && frame.lights[i].axis.w < 0.5) {
            out.specular += lit * (rho_s * ksk_brdf(n, s.l, v, m));
        }
    }
    return out;
}

// The lights and the environment at a point (`occlusion`: the point's share of the sky).
fn all_light(pos: vec3<f32>, pos_offset: vec3<f32>, n: vec3<f32>, n_geo: vec3<f32>, v: vec3<f32>, rho_s: f32, occlusion: f32, parts: u32) -> DirectLight {
    var out = direct_light(pos, pos_offset, n, n_geo, v, rho_s, parts);
    if ((parts & DIFFUSE_PART) != 0u) {
        out.diffuse += environment_diffuse(n, rho_s, occlusion);
    }
    if ((parts & SPECULAR_PART) != 0u) {
        out.specular += environment_specular(n, v, rho_s, occlusion);
    }
    return out;
}

fn incident_diffuse(pos: vec3<f32>, pos_offset: vec3<f32>, n: vec3<f32>, n_geo: vec3<f32>, rho_s: f32, occlusion: f32) -> vec3<f32> {
    return all_light(pos, pos_offset, n, n_geo, n, rho_s, occlusion, DIFFUSE_PART).diffuse;
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}
