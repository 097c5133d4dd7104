// Shared by every pass of the skin renderer: the frame uniform, lights with shadows, the
// Kelemen/Szirmay-Kalos specular with its lookup tables. Units: positions in world units (the
// instance's transform takes the model there), profile variances in mm² (eye.w converts: mm per
// world unit).

const MAX_LIGHTS: u32 = 4u;
const MAX_GAUSSIANS: u32 = 8u;
const PI: f32 = 3.14159265358979;
const F0_SKIN: f32 = 0.028;

struct Light {
    // x: kind (0 directional, 1 spot, 2 point); y: shadow layer (< 0: no shadow; a point light's
    // six cube faces are this layer and the five after it); z: cos(half cone); w: reference distance
    kind: vec4<f32>,
    // directional: xyz = unit direction toward the light; spot, point: xyz = position
    dir_pos: vec4<f32>,
    // spot: xyz = unit axis from the light toward its target; point: x, y = near and far of the
    // cube faces' depth, z = tan of half their field of view (render::shadow::cube_face_scale);
    // directional: w = 1 for a source taken out of the environment (it adds to the diffuse only:
    // the prefiltered panorama holds its specular)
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
    // The dual specular lobe: x, y: Beckmann roughness of lobes 1 and 2 (at the roughness
    // setting; a material's own roughness scales both), z: the share of lobe 2, w: 1 = on.
    lobes: vec4<f32>,
    // x: how many profiles `profiles` holds (1 to MAX_PROFILES); y: 1 = the shadow maps were
    // rasterised in compute (shadow_words, filtered by hand), 0 = by the raster pipeline
    // (shadow_maps, through the comparison sampler); z: the first Gaussian of the chain kept at
    // half resolution (its layers in composite.wgsl's half_gaussians; the count when none).
    profile_info: vec4<f32>,
    // Every profile of the frame on the chain's Gaussians: profiles[k][i].rgb = profile k's
    // weight of Gaussian i (variance gaussians[i].a); profile 0 is the renderer's own.
    profiles: array<array<vec4<f32>, 8>, 8>,
}

const MAX_PROFILES: u32 = 8u;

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
// The shadow maps as the compute rasteriser keeps them (render::shadow_compute): per texel the
// complement of the nearest depth's bits, 0 where nothing was drawn; size² words a layer, layer
// after layer, as shadow_maps. One word when the raster pipeline draws shadow_maps.
@group(0) @binding(10) var<storage, read> shadow_words: array<u32>;
// Their translucent entries, the same texels: x the atlas UV word (or the no-entry word), y the
// complement of the distance's ordered bits (0: nothing drawn) — shadow_compute.wgsl's 64-bit
// words, read as two 32-bit halves (low first).
@group(0) @binding(11) var<storage, read> tsm_words: array<vec2<u32>>;

// Texel (x, y) of compute shadow layer `layer`: its depth word.
fn shadow_word(x: i32, y: i32, layer: i32) -> u32 {
    let size = u32(frame.params1.w);
    return shadow_words[(u32(layer) * size + u32(y)) * size + u32(x)];
}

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

// The specular lobes at Beckmann roughness m: one lobe of roughness m, or, with the dual lobe on,
// lobes of roughness m1·k and m2·k (k = m over the roughness setting, so a material's own
// roughness scales both) weighted 1 − mix and mix.
struct Lobes {
    m1: f32,
    m2: f32,
    mix_: f32,
}

fn lobes_at(m: f32) -> Lobes {
    var l: Lobes;
    l.m1 = m;
    l.m2 = m;
    l.mix_ = 0.0;
    if (frame.lobes.w > 0.5) {
        let k = m / max(frame.params0.y, 1e-3);
        l.m1 = clamp(frame.lobes.x * k, 0.02, 1.0);
        l.m2 = clamp(frame.lobes.y * k, 0.02, 1.0);
        l.mix_ = frame.lobes.z;
    }
    return l;
}

// The KSK BRDF of the lobes at roughness m, with rho_s = 1.
fn ksk_lobes(n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, m: f32) -> f32 {
    let lobes = lobes_at(m);
    let a = ksk_brdf(n, l, v, lobes.m1);
    if (lobes.mix_ <= 0.0) {
        return a;
    }
    return mix(a, ksk_brdf(n, l, v, lobes.m2), lobes.mix_);
}

// ρdt of the lobes at roughness m: the lobes' ρdt mixed as the lobes are (ρr is linear in the BRDF).
fn rho_dt_lobes(cos_theta: f32, m: f32) -> f32 {
    let lobes = lobes_at(m);
    let a = lut_lookup(rho_dt_lut, max(cos_theta, 0.0), lobes.m1);
    if (lobes.mix_ <= 0.0) {
        return a;
    }
    return mix(a, lut_lookup(rho_dt_lut, max(cos_theta, 0.0), lobes.m2), lobes.mix_);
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

// What the surface reflection leaves for the diffuse term: 1 - rho_s·(1 - rho_dt), over the lobes
// at roughness m.
fn diffuse_transmittance(cos_theta: f32, m: f32, rho_s: f32) -> f32 {
    let t = rho_dt_lobes(cos_theta, m);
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
        var edge = 1.0;
        if (light.kind.x < 1.5) {
            // A spot: a smooth edge over the outer 10% of the cone's cosine range.
            let cos_axis = dot(-s.l, light.axis.xyz);
            edge = smoothstep(light.kind.z, mix(light.kind.z, 1.0, 0.1), cos_axis);
        }
        let ref_d = light.kind.w;
        s.irradiance = light.radiance.rgb * edge * (ref_d * ref_d / dist2);
    }
    return s;
}

// A point light's cube face f (render::shadow::CUBE_FACES): its forward, right and up axes.
fn cube_face(f: u32) -> mat3x3<f32> {
    switch f {
        case 0u: { return mat3x3<f32>(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0, 1.0, 0.0)); }
        case 1u: { return mat3x3<f32>(vec3<f32>(-1.0, 0.0, 0.0), vec3<f32>(0.0, 0.0, -1.0), vec3<f32>(0.0, 1.0, 0.0)); }
        case 2u: { return mat3x3<f32>(vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(-1.0, 0.0, 0.0), vec3<f32>(0.0, 0.0, -1.0)); }
        case 3u: { return mat3x3<f32>(vec3<f32>(0.0, -1.0, 0.0), vec3<f32>(-1.0, 0.0, 0.0), vec3<f32>(0.0, 0.0, 1.0)); }
        case 4u: { return mat3x3<f32>(vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(-1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0)); }
        default: { return mat3x3<f32>(vec3<f32>(0.0, 0.0, -1.0), vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 1.0, 0.0)); }
    }
}

// The face a direction from a point light falls in: the axis of its largest component
// (render::shadow::cube_face_of). The faces overlap by three texels, so ties may go either way.
fn cube_face_of(d: vec3<f32>) -> u32 {
    let a = abs(d);
    if (a.x >= a.y && a.x >= a.z) {
        return select(1u, 0u, d.x >= 0.0);
    }
    if (a.y >= a.z) {
        return select(3u, 2u, d.y >= 0.0);
    }
    return select(5u, 4u, d.z >= 0.0);
}

// Where a world position lies in light i's shadow maps: xy in [0,1], z depth, and the layer
// (< 0: the light casts no shadow). A point light's cube face is projected as
// render::shadow::cube_face_view_proj does: perspective along the face's forward axis, depth
// far·(1 − near/z)/(far − near).
struct ShadowCoord {
    c: vec3<f32>,
    layer: i32,
}

fn shadow_coord(i: u32, pos: vec3<f32>) -> ShadowCoord {
    let light = frame.lights[i];
    var out: ShadowCoord;
    out.layer = select(i32(light.kind.y), -1, light.kind.y < 0.0);
    var ndc: vec3<f32>;
    if (light.kind.x > 1.5) {
        let d = pos - light.dir_pos.xyz;
        let f = cube_face_of(d);
        let axes = cube_face(f);
        let z = max(dot(d, axes[0]), 1e-12);
        let near = light.axis.x;
        let far = light.axis.y;
        let xy = vec2<f32>(dot(d, axes[1]), dot(d, axes[2])) / (z * light.axis.z);
        ndc = vec3<f32>(xy, far * (1.0 - near / z) / (far - near));
        out.layer += select(i32(f), 0, out.layer < 0);
    } else {
        let clip = light.view_proj * vec4<f32>(pos, 1.0);
        ndc = clip.xyz / clip.w;
    }
    out.c = vec3<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5, ndc.z);
    return out;
}

// Percentage-closer filtering: 4×4 bilinear comparisons (a 5×5 texel footprint).
fn shadow_visibility(i: u32, pos: vec3<f32>, n_geo: vec3<f32>) -> f32 {
    let sc = shadow_coord(i, pos);
    if (sc.layer < 0) {
        return 1.0;
    }
    let texel = 1.0 / frame.params1.w;
    let c = sc.c;
    if (c.x < 0.0 || c.x > 1.0 || c.y < 0.0 || c.y > 1.0 || c.z > 1.0) {
        return 1.0;
    }
    if (frame.profile_info.y > 0.5) {
        return shadow_visibility_by_hand(c, sc.layer);
    }
    var sum = 0.0;
    for (var y = -1.5; y <= 1.5; y += 1.0) {
        for (var x = -1.5; x <= 1.5; x += 1.0) {
            sum += textureSampleCompareLevel(shadow_maps, shadow_sampler, c.xy + vec2<f32>(x, y) * texel, sc.layer, c.z);
        }
    }
    return sum / 16.0;
}

// The same filter over the compute rasteriser's float layers: the sixteen bilinear comparisons
// (depth ≤ texel, edges clamped) add up to one 5×5 footprint whose columns and rows weigh
// 1 − f, 1, 1, 1, f (the taps sit a whole texel apart, so all share the fraction f).
fn shadow_visibility_by_hand(c: vec3<f32>, layer: i32) -> f32 {
    let size = i32(frame.params1.w);
    let t = c.xy * frame.params1.w - 2.0;
    let base = vec2<i32>(floor(t));
    let f = t - floor(t);
    var sum = 0.0;
    for (var j = 0; j < 5; j++) {
        let wy = select(select(1.0, f.y, j == 4), 1.0 - f.y, j == 0);
        let y = clamp(base.y + j, 0, size - 1);
        var row = 0.0;
        for (var i = 0; i < 5; i++) {
            let wx = select(select(1.0, f.x, i == 4), 1.0 - f.x, i == 0);
            let x = clamp(base.x + i, 0, size - 1);
            // Nothing drawn: depth 1, as the raster layers' clear.
            let kept = shadow_word(x, y, layer);
            let d = select(bitcast<f32>(~kept), 1.0, kept == 0u);
            row += select(0.0, wx, c.z <= d);
        }
        sum += wy * row;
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
        if (frame.lights[i].kind.y < 0.0) {
            continue;
        }
        let s = light_sample(i, pos);
        let n_dot_l = dot(n_geo, s.l);
        if (n_dot_l > 0.0 || max(s.irradiance.r, max(s.irradiance.g, s.irradiance.b)) <= 0.0) {
            continue;
        }
        let sc = shadow_coord(i, pos);
        let c = sc.c;
        if (c.x < 0.0 || c.x >= 1.0 || c.y < 0.0 || c.y >= 1.0) {
            continue;
        }
        let texel = clamp(vec2<i32>(c.xy * f32(size)), vec2<i32>(0), vec2<i32>(size - 1));
        var entry: vec2<u32>;
        if (frame.profile_info.y > 0.5) {
            // The compute rasteriser's words (shadow_compute.wgsl): nothing drawn is no entry.
            let w = tsm_words[(u32(sc.layer) * u32(size) + u32(texel.y)) * u32(size) + u32(texel.x)];
            if (w.y == 0u) {
                continue;
            }
            entry = vec2<u32>(w.x, bitcast<u32>(from_ordered_bits(~w.y)));
        } else {
            entry = textureLoad(tsm_maps, texel, sc.layer, 0).xy;
        }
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

// Σ cᵢ·yᵢ over the nine coefficients, with constant indices: a loop indexing the basis array
// dynamically, beside the shadow filter's comparisons, made the irradiance pass 4.5× slower on
// the H100 (docs/PERFORMANCE.md, "The irradiance pass"). The same sums in the same order.
fn sh_sum_irradiance(y: array<f32, 9>) -> vec3<f32> {
    let c = &frame.env_irradiance;
    return (*c)[0].rgb * y[0] + (*c)[1].rgb * y[1] + (*c)[2].rgb * y[2] + (*c)[3].rgb * y[3]
        + (*c)[4].rgb * y[4] + (*c)[5].rgb * y[5] + (*c)[6].rgb * y[6] + (*c)[7].rgb * y[7]
        + (*c)[8].rgb * y[8];
}

fn sh_sum_share(y: array<f32, 9>) -> vec3<f32> {
    let c = &frame.env_specular_share;
    return (*c)[0].rgb * y[0] + (*c)[1].rgb * y[1] + (*c)[2].rgb * y[2] + (*c)[3].rgb * y[3]
        + (*c)[4].rgb * y[4] + (*c)[5].rgb * y[5] + (*c)[6].rgb * y[6] + (*c)[7].rgb * y[7]
        + (*c)[8].rgb * y[8];
}

// The environment's light entering the skin at normal n: its irradiance less what the specular
// layer reflects (per direction, through the SH kernel of ibl::sh), times the occlusion.
fn environment_diffuse(n: vec3<f32>, rho_s: f32, occlusion: f32) -> vec3<f32> {
    let y = sh_basis(n);
    var e = sh_sum_irradiance(y);
    let share = sh_sum_share(y);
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
// The prefiltered layers' Beckmann roughness (ibl::prefilter::ROUGHNESS_LEVELS).
const ENV_ROUGHNESS_LEVELS = array<f32, 6>(0.1, 0.2, 0.3, 0.45, 0.65, 1.0);

// The fractional layer of roughness m (ibl::prefilter::layer_position).
fn environment_layer(m: f32) -> f32 {
    if (m <= ENV_ROUGHNESS_LEVELS[0]) {
        return 0.0;
    }
    for (var i = 0u; i < 5u; i++) {
        if (m <= ENV_ROUGHNESS_LEVELS[i + 1u]) {
            return f32(i) + (m - ENV_ROUGHNESS_LEVELS[i]) / (ENV_ROUGHNESS_LEVELS[i + 1u] - ENV_ROUGHNESS_LEVELS[i]);
        }
    }
    return 5.0;
}

// The environment prefiltered by the Beckmann lobe of roughness m, along direction r.
fn prefiltered_environment(r: vec3<f32>, m: f32) -> vec3<f32> {
    let uv = environment_uv(r);
    let position = environment_layer(m);
    let layers = i32(textureNumLayers(env_specular));
    let l0 = i32(floor(position));
    let t = position - f32(l0);
    let a = textureSampleLevel(env_specular, env_sampler, uv, clamp(l0, 0, layers - 1), 0.0).rgb;
    let b = textureSampleLevel(env_specular, env_sampler, uv, clamp(l0 + 1, 0, layers - 1), 0.0).rgb;
    return mix(a, b, t) * frame.env.w;
}

fn environment_specular(n: vec3<f32>, v: vec3<f32>, rho_s: f32, occlusion: f32, m: f32) -> vec3<f32> {
    if (frame.env.x < 0.5 || frame.flags.y == 0u) {
        return vec3<f32>(0.0);
    }
    let n_dot_v = max(dot(n, v), 0.0);
    let r = reflect(-v, n);
    let lobes = lobes_at(m);
    var radiance = prefiltered_environment(r, lobes.m1) * (1.0 - lut_lookup(rho_dt_lut, n_dot_v, lobes.m1));
    if (lobes.mix_ > 0.0) {
        let second = prefiltered_environment(r, lobes.m2) * (1.0 - lut_lookup(rho_dt_lut, n_dot_v, lobes.m2));
        radiance = mix(radiance, second, lobes.mix_);
    }
    return radiance * (rho_s * specular_occlusion(n_dot_v, occlusion, m));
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

fn direct_light(pos: vec3<f32>, pos_offset: vec3<f32>, n: vec3<f32>, n_geo: vec3<f32>, v: vec3<f32>, rho_s: f32, m: f32, parts: u32) -> DirectLight {
    var out: DirectLight;
    out.diffuse = vec3<f32>(0.0);
    out.specular = vec3<f32>(0.0);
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
            out.specular += lit * (rho_s * ksk_lobes(n, s.l, v, m));
        }
    }
    return out;
}

// The lights and the environment at a point (`occlusion`: the point's share of the sky; `m`: the
// skin's Beckmann roughness there).
fn all_light(pos: vec3<f32>, pos_offset: vec3<f32>, n: vec3<f32>, n_geo: vec3<f32>, v: vec3<f32>, rho_s: f32, m: f32, occlusion: f32, parts: u32) -> DirectLight {
    var out = direct_light(pos, pos_offset, n, n_geo, v, rho_s, m, parts);
    if ((parts & DIFFUSE_PART) != 0u) {
        out.diffuse += environment_diffuse(n, rho_s, occlusion);
    }
    if ((parts & SPECULAR_PART) != 0u) {
        out.specular += environment_specular(n, v, rho_s, occlusion, m);
    }
    return out;
}

fn incident_diffuse(pos: vec3<f32>, pos_offset: vec3<f32>, n: vec3<f32>, n_geo: vec3<f32>, rho_s: f32, m: f32, occlusion: f32) -> vec3<f32> {
    return all_light(pos, pos_offset, n, n_geo, n, rho_s, m, occlusion, DIFFUSE_PART).diffuse;
}

// A skin texel's roughness as the atlas stores it (the face normal's w, 0: the frame's setting).
fn skin_roughness(stored: f32) -> f32 {
    return select(frame.params0.y, stored, stored > 0.0);
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}
