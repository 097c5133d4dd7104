// Final pass, in screen space: diffuse = Σ wᵢ·Gaussianᵢ(atlas uv) · albedo^(1-mix) ·
// (1 - rho_s·(1 - rho_dt(N·V))), plus KSK specular per light. Primitives without an atlas
// (atlas_uv < 0) and --no-sss get the unscattered irradiance computed here instead.
//
// fs_screen_space is the same pass for screen-space scattering (screen_space.wgsl): it writes the
// light entering the skin, the exit factor and the view depth for the screen-space blurs, and the
// light that is not blurred (specular, transmitted, unscattered primitives) on its own.

// gpu_mesh::MaterialUniform.
struct Material {
    base_color: vec4<f32>,
    // x: albedo map, y: normal map, z: specular map (1 = present), w: specular scale
    maps: vec4<f32>,
    // x: 1 = standard (metallic-roughness) surface, 0 = skin; y: perceptual roughness; z: metallic;
    // w: alpha: > 0 the mask's cutoff, 0 opaque, −1 blended
    shading: vec4<f32>,
    // x: metallic-roughness map, y: occlusion map, z: emissive map (1 = present); w: occlusion strength
    maps2: vec4<f32>,
    // rgb: emissive factor; a: 1 = a profile map
    emissive: vec4<f32>,
    // x: the skin's Beckmann roughness (0: the setting's); y: the roughness map's factor
    skin: vec4<f32>,
    // The material's weight of each of the frame's profiles.
    profile_weights: array<vec4<f32>, 2>,
    // The frame's profile behind each channel of the profile map (≥ 8: none).
    map_profiles: vec4<u32>,
}
@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var albedo_map: texture_2d<f32>;
@group(1) @binding(2) var normal_map: texture_2d<f32>;
@group(1) @binding(3) var specular_map: texture_2d<f32>;
@group(1) @binding(4) var material_sampler: sampler;
@group(1) @binding(5) var metallic_roughness_map: texture_2d<f32>;
@group(1) @binding(6) var occlusion_map: texture_2d<f32>;
@group(1) @binding(7) var emissive_map: texture_2d<f32>;
@group(1) @binding(8) var profile_map: texture_2d<f32>;

// The chain's Gaussians at the atlas's resolution, then those it keeps at half resolution
// (Gaussians frame.profile_info.z.., half the side), read alike through the linear sampler.
@group(2) @binding(0) var gaussians: texture_2d_array<f32>;
@group(2) @binding(1) var half_gaussians: texture_2d_array<f32>;

// Screen-space scattering has no atlas Gaussians: group 2 then holds the irradiance atlas as its
// only layer, and transmission reads that layer for every Gaussian.
override SCREEN_SPACE: bool = false;

// Gaussian i of the chain at atlas coordinates uv (premultiplied: rgb by the weight in a).
fn gaussian_at(uv: vec2<f32>, i: u32) -> vec4<f32> {
    if (SCREEN_SPACE) {
        return textureSampleLevel(gaussians, linear_sampler, uv, 0, 0.0);
    }
    let first_half = u32(frame.profile_info.z);
    if (i < first_half) {
        return textureSampleLevel(gaussians, linear_sampler, uv, i32(i), 0.0);
    }
    return textureSampleLevel(half_gaussians, linear_sampler, uv, i32(i - first_half), 0.0);
}

struct VsOut {
    // Invariant: the depth pre-pass and the shading pass must compute the same depth.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv: vec2<f32>,
    @location(4) atlas_uv: vec2<f32>,
    // Distance from the camera along its axis, world units (clip w of a perspective projection).
    @location(5) view_depth: f32,
    // The vertices' ambient occlusion, interpolated.
    @location(6) occlusion: f32,
}

@vertex
fn vs_main(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) tangent: vec4<f32>,
    @location(3) uv: vec2<f32>,
    @location(4) atlas_uv: vec2<f32>,
    @location(5) occlusion: f32,
) -> VsOut {
    var o: VsOut;
    o.occlusion = occlusion;
    o.world = world_position(position);
    o.clip = frame.view_proj * vec4<f32>(o.world, 1.0);
    o.normal = world_direction(normal);
    o.tangent = vec4<f32>(world_direction(tangent.xyz), tangent.w);
    o.uv = uv;
    o.atlas_uv = atlas_uv;
    o.view_depth = o.clip.w;
    return o;
}

// A point of the surface as the shading needs it: what the vertex stage interpolates, with the
// material UV's screen derivatives and the triangle's plane. The fragment entries take it from
// the rasteriser (fragment_point); the visibility buffer's compute shading rebuilds it from the
// triangle and the pixel's ray (visibility.wgsl).
struct SurfacePoint {
    world: vec3<f32>,
    // The interpolated vertex normal and tangent (world), not yet normalised.
    normal: vec3<f32>,
    tangent: vec4<f32>,
    uv: vec2<f32>,
    // d(uv)/dx and d(uv)/dy per pixel, for the material maps' filtering.
    uv_dx: vec2<f32>,
    uv_dy: vec2<f32>,
    atlas_uv: vec2<f32>,
    view_depth: f32,
    occlusion: f32,
    // A normal of the triangle's plane (either orientation; zero where unknown).
    plane: vec3<f32>,
    front: bool,
}

fn fragment_point(in: VsOut, front: bool) -> SurfacePoint {
    var p: SurfacePoint;
    p.world = in.world;
    p.normal = in.normal;
    p.tangent = in.tangent;
    p.uv = in.uv;
    p.uv_dx = dpdx(in.uv);
    p.uv_dy = dpdy(in.uv);
    p.atlas_uv = in.atlas_uv;
    p.view_depth = in.view_depth;
    p.occlusion = in.occlusion;
    // The plane of the triangle: the position's screen derivatives lie in it.
    p.plane = cross(dpdx(in.world), dpdy(in.world));
    p.front = front;
    return p;
}

// How much of each of the frame's profiles scatters at a texel: the material's own, or its
// profile map's blend (normalised; a texel of the map that weighs nothing takes the material's).
fn profile_blend(p: SurfacePoint) -> array<f32, 8> {
    var b: array<f32, 8>;
    for (var k = 0u; k < 8u; k++) {
        b[k] = material.profile_weights[k / 4u][k % 4u];
    }
    if (material.emissive.a > 0.5) {
        let t = textureSampleLevel(profile_map, material_sampler, p.uv, 0.0);
        let total = t.r + t.g + t.b + t.a;
        if (total > 1e-4) {
            for (var k = 0u; k < 8u; k++) {
                b[k] = 0.0;
            }
            for (var c = 0u; c < 4u; c++) {
                let slot = material.map_profiles[c];
                if (slot < MAX_PROFILES) {
                    b[slot] += t[c] / total;
                }
            }
        }
    }
    return b;
}

// The weight per channel of each Gaussian of the chain for a profile blend.
fn gaussian_weights(blend: array<f32, 8>) -> array<vec3<f32>, 8> {
    var w: array<vec3<f32>, 8>;
    let profiles = u32(frame.profile_info.x);
    for (var k = 0u; k < profiles; k++) {
        if (blend[k] > 0.0) {
            for (var i = 0u; i < MAX_GAUSSIANS; i++) {
                w[i] += blend[k] * frame.profiles[k][i].rgb;
            }
        }
    }
    return w;
}

fn scattered_irradiance(uv: vec2<f32>, w: array<vec3<f32>, 8>) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    let count = u32(frame.params1.y);
    for (var i = 0u; i < count; i++) {
        let g = gaussian_at(uv, i);
        if (g.a > 1e-4) {
            sum += w[i] * g.rgb / g.a;
        }
    }
    return sum;
}

// Light that crossed the object: a 3D Gaussian factors, G(v, √(r² + d²)) = G(v, r)·exp(−d²/2v),
// so Σ wᵢ·exp(−d²/(2vᵢ))·Gaussianᵢ at the entry point (variances and d in mm), with the weights of
// the profile where the light leaves.
fn transmitted_irradiance(c: Crossing, w: array<vec3<f32>, 8>) -> vec3<f32> {
    var sum = vec3<f32>(0.0);
    if (c.thickness_mm < 0.0) {
        return sum;
    }
    let count = u32(frame.params1.y);
    let d2 = c.thickness_mm * c.thickness_mm;
    for (var i = 0u; i < count; i++) {
        let g = gaussian_at(c.entry_uv, i);
        if (g.a > 1e-4) {
            sum += w[i] * exp(-d2 / (2.0 * frame.gaussians[i].a)) * g.rgb / g.a;
        }
    }
    return sum * c.weight;
}

// What both fragment entries need at a point of the surface.
struct Surface {
    n: vec3<f32>,
    // The interpolated vertex normal (on the side the camera sees), and the triangle's own.
    n_geo: vec3<f32>,
    face: vec3<f32>,
    albedo: vec3<f32>,
    // base colour alpha × albedo map alpha
    alpha: f32,
    rho_s: f32,
    // The skin's Beckmann roughness here.
    m: f32,
    v: vec3<f32>,
    // Shadow-lookup position, 0.5 mm out along the triangle's normal (against acne).
    lookup: vec3<f32>,
    // Scattered (sss on, a skin material in the atlas, not blended) rather than lit directly.
    scatter: bool,
    // A standard (metallic-roughness) surface, and what it is made of.
    standard: bool,
    material: StandardSurface,
    emitted: vec3<f32>,
}

fn surface_at(in: SurfacePoint) -> Surface {
    var s: Surface;
    s.n_geo = normalize(in.normal);
    if (!in.front) {
        s.n_geo = -s.n_geo;
    }
    let c = in.plane;
    s.face = s.n_geo;
    if (dot(c, c) > 0.0) {
        s.face = normalize(c);
        s.face = select(s.face, -s.face, dot(s.face, s.n_geo) < 0.0);
    }
    s.n = s.n_geo;
    if (material.maps.y > 0.5) {
        let t = normalize(in.tangent.xyz - s.n_geo * dot(s.n_geo, in.tangent.xyz));
        let b = in.tangent.w * cross(s.n_geo, t);
        let m = material_sample(normal_map, in).xyz * 2.0 - 1.0;
        s.n = normalize(t * m.x - b * m.y + s.n_geo * m.z);
    }
    s.albedo = material.base_color.rgb;
    s.alpha = material.base_color.a;
    if (material.maps.x > 0.5) {
        let a = material_sample(albedo_map, in);
        s.albedo *= a.rgb;
        s.alpha *= a.a;
    }
    s.rho_s = frame.params0.z;
    if (material.maps.z > 0.5) {
        s.rho_s *= material_sample(specular_map, in).r * material.maps.w;
    }
    let mr = material_sample(metallic_roughness_map, in);
    s.m = frame.params0.y;
    if (material.maps2.x > 0.5) {
        let r = material.skin.y * mr.g;
        s.m = clamp(r * r, 0.08, 1.0);
    } else if (material.skin.x > 0.0) {
        s.m = material.skin.x;
    }
    s.standard = material.shading.x > 0.5;
    s.material.base = s.albedo;
    s.material.roughness = max(material.shading.y, 0.03);
    s.material.metallic = material.shading.z;
    if (material.maps2.x > 0.5) {
        s.material.roughness = max(material.shading.y * mr.g, 0.03);
        s.material.metallic = material.shading.z * mr.b;
    }
    s.material.occlusion = 1.0;
    if (material.maps2.y > 0.5) {
        let o = material_sample(occlusion_map, in).r;
        s.material.occlusion = 1.0 + material.maps2.w * (o - 1.0);
    }
    s.emitted = material.emissive.rgb;
    if (material.maps2.z > 0.5) {
        s.emitted *= material_sample(emissive_map, in).rgb;
    }
    s.v = normalize(frame.eye.xyz - in.world);
    s.lookup = in.world + s.face * (0.5 / frame.eye.w);
    s.scatter = frame.flags.x != 0u && in.atlas_uv.x >= 0.0 && !s.standard && material.shading.w >= 0.0;
    return s;
}

// Alpha-masked materials: a hole where the alpha is below the cutoff.
fn masked_out(s: Surface) -> bool {
    return material.shading.w > 0.0 && s.alpha < material.shading.w;
}

// The depth pre-pass of masked materials: their holes write no depth.
@fragment
fn fs_depth_mask(in: VsOut) {
    var alpha = material.base_color.a;
    if (material.maps.x > 0.5) {
        alpha *= textureSample(albedo_map, material_sampler, in.uv).a;
    }
    if (alpha < material.shading.w) {
        discard;
    }
}

// Light through thin parts and where it entered (translucent shadow maps), if they are on.
fn crossing_at(in: SurfacePoint, s: Surface) -> Crossing {
    var crossing: Crossing;
    crossing.thickness_mm = -1.0;
    if (s.scatter && frame.flags.z != 0u) {
        crossing = thinnest_crossing(in.world, s.n_geo);
    }
    return crossing;
}

// What the specular reflection leaves for the light leaving the skin toward the eye.
fn exit_transmittance(s: Surface) -> f32 {
    if (frame.flags.y == 0u) {
        return 1.0;
    }
    return diffuse_transmittance(dot(s.n, s.v), s.m, s.rho_s);
}

// The lights at the point: the specular always, the light entering the skin where `diffuse`.
fn lights_at(in: SurfacePoint, s: Surface, diffuse: bool) -> DirectLight {
    let parts = select(SPECULAR_PART, DIFFUSE_PART | SPECULAR_PART, diffuse);
    return all_light(in.world, s.lookup, s.n, s.face, s.v, s.rho_s, s.m, clamp(in.occlusion, 0.0, 1.0), parts);
}

// A standard surface's light toward the eye (diffuse and specular apart, emission in the diffuse).
fn standard_at(in: SurfacePoint, s: Surface) -> DirectLight {
    var light = standard_light(in.world, s.lookup, s.n, s.face, s.v, s.material, in.occlusion);
    light.diffuse += s.emitted;
    return light;
}

// Texture space's shading of one point: the colour (premultiplied; alpha the coverage, or a
// blended material's own), or masked out (a hole of an alpha-masked material).
struct Shaded {
    color: vec4<f32>,
    masked: bool,
}

@fragment
fn fs_main(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let shaded = shade_texture_space(fragment_point(in, front));
    if (shaded.masked) {
        discard;
    }
    return shaded.color;
}

fn shade_texture_space(in: SurfacePoint) -> Shaded {
    let s = surface_at(in);
    var shaded: Shaded;
    shaded.masked = masked_out(s);
    if (shaded.masked) {
        return shaded;
    }
    let mix_ = frame.params0.x;
    let crossing = crossing_at(in, s);
    var diffuse: vec3<f32>;
    var specular: vec3<f32>;
    var transmitted = vec3<f32>(0.0);
    if (s.standard) {
        let light = standard_at(in, s);
        diffuse = light.diffuse;
        specular = light.specular;
    } else {
        // The atlas holds the light entering scattered skin; elsewhere it is computed here.
        let light = lights_at(in, s, !s.scatter);
        var irradiance: vec3<f32>;
        if (s.scatter) {
            let w = gaussian_weights(profile_blend(in));
            let post = pow(max(s.albedo, vec3<f32>(0.0)), vec3<f32>(1.0 - mix_));
            transmitted = transmitted_irradiance(crossing, w) * post;
            irradiance = scattered_irradiance(in.atlas_uv, w) * post + transmitted;
        } else {
            irradiance = light.diffuse * s.albedo;
        }
        diffuse = irradiance * exit_transmittance(s);
        specular = light.specular;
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
    } else if (frame.flags.w == 5u) {
        out = vec3<f32>(clamp(in.occlusion, 0.0, 1.0));
    }
    // Alpha: the model covers this pixel (the background leaves 0); a blended material's own.
    let alpha = select(1.0, clamp(s.alpha, 0.0, 1.0), material.shading.w < 0.0);
    shaded.color = vec4<f32>(out * alpha, alpha);
    return shaded;
}

// The background: a full-screen triangle at the far plane (drawn where the depth pre-pass left
// the cleared depth), showing the environment along each pixel's view ray.
struct BackgroundOut {
    // Invariant: drawn with an Equal depth test against the cleared far plane.
    @builtin(position) @invariant clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
}

@vertex
fn vs_background(@builtin(vertex_index) i: u32) -> BackgroundOut {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    var o: BackgroundOut;
    o.clip = vec4<f32>(xy, 1.0, 1.0);
    o.ndc = xy;
    return o;
}

fn background_radiance(ndc: vec2<f32>) -> vec3<f32> {
    let far = frame.inv_view_proj * vec4<f32>(ndc, 1.0, 1.0);
    let d = normalize(far.xyz / far.w - frame.eye.xyz);
    return textureSampleLevel(env_panorama, env_sampler, environment_uv(d), 0.0).rgb * frame.env.w;
}

@fragment
fn fs_background(in: BackgroundOut) -> @location(0) vec4<f32> {
    return vec4<f32>(background_radiance(in.ndc), 0.0);
}

struct ScreenSpaceOut {
    // Light entering the skin × albedo^mix, to be blurred.
    @location(0) irradiance: vec4<f32>,
    // The rest in one target (two targets cost less than four here), see pack_screen_surface.
    @location(1) surface: vec4<u32>,
    // The blend of the frame's profiles at the pixel: eight 8-bit weights (pack4x8unorm pairs).
    @location(2) profiles: vec2<u32>,
}

// x, y, z: as f16 pairs, the light that is not blurred (specular, transmitted, primitives drawn
// without scattering) and the exit factor albedo^(1−mix)·(1 − ρs·(1 − ρdt(N·V))) that the
// blurred light is multiplied by; w: f32 bits of the view depth (world units) where the skin is,
// minus it where the model is drawn without scattering, 0 where the background shows.
// screen_space.wgsl unpacks it.
fn pack_screen_surface(direct: vec3<f32>, exit_factor: vec3<f32>, view_depth: f32) -> vec4<u32> {
    return vec4<u32>(
        pack2x16float(direct.rg),
        pack2x16float(vec2<f32>(direct.b, exit_factor.r)),
        pack2x16float(exit_factor.gb),
        bitcast<u32>(view_depth),
    );
}

@fragment
fn fs_background_screen_space(in: BackgroundOut) -> ScreenSpaceOut {
    var o: ScreenSpaceOut;
    o.irradiance = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    o.surface = pack_screen_surface(background_radiance(in.ndc), vec3<f32>(0.0), 0.0);
    o.profiles = vec2<u32>(0u);
    return o;
}

@fragment
fn fs_screen_space(in: VsOut, @builtin(front_facing) front: bool) -> ScreenSpaceOut {
    let shaded = shade_screen_space(fragment_point(in, front));
    if (shaded.masked) {
        discard;
    }
    return shaded.out;
}

// Screen space's targets at one point, or masked out.
struct ScreenShaded {
    out: ScreenSpaceOut,
    masked: bool,
}

fn shade_screen_space(in: SurfacePoint) -> ScreenShaded {
    let s = surface_at(in);
    var shaded: ScreenShaded;
    shaded.masked = masked_out(s);
    if (shaded.masked) {
        return shaded;
    }
    let mix_ = frame.params0.x;
    let crossing = crossing_at(in, s);
    let t_out = exit_transmittance(s);
    var o: ScreenSpaceOut;
    o.irradiance = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    o.profiles = vec2<u32>(0u);
    var exit_factor = vec3<f32>(0.0);
    var view_depth = 0.0;
    var diffuse: vec3<f32>;
    var specular: vec3<f32>;
    var transmitted = vec3<f32>(0.0);
    if (s.standard) {
        let light = standard_at(in, s);
        diffuse = light.diffuse;
        specular = light.specular;
        // Covered but not scattered: the blurs see no skin here (depth ≤ 0), the combine sees
        // the model.
        view_depth = -in.view_depth;
    } else {
        let light = lights_at(in, s, true);
        specular = light.specular;
        if (s.scatter) {
            let blend = profile_blend(in);
            let w = gaussian_weights(blend);
            let albedo = max(s.albedo, vec3<f32>(0.0));
            let post = pow(albedo, vec3<f32>(1.0 - mix_));
            transmitted = transmitted_irradiance(crossing, w) * post;
            diffuse = transmitted * t_out;
            o.irradiance = vec4<f32>(light.diffuse * pow(albedo, vec3<f32>(mix_)), 1.0);
            o.profiles = vec2<u32>(
                pack4x8unorm(vec4<f32>(blend[0], blend[1], blend[2], blend[3])),
                pack4x8unorm(vec4<f32>(blend[4], blend[5], blend[6], blend[7])),
            );
            exit_factor = post * t_out;
            view_depth = in.view_depth;
        } else {
            diffuse = light.diffuse * s.albedo * t_out;
            view_depth = -in.view_depth;
        }
    }
    var direct = diffuse + specular;
    if (frame.flags.w >= 2u) {
        // Views without the scattered light.
        o.irradiance = vec4<f32>(0.0, 0.0, 0.0, 1.0);
        if (frame.flags.w == 2u) {
            direct = specular;
        } else if (frame.flags.w == 3u) {
            direct = vec3<f32>(max(crossing.thickness_mm, 0.0) * 0.1);
        } else if (frame.flags.w == 5u) {
            direct = vec3<f32>(clamp(in.occlusion, 0.0, 1.0));
        } else {
            direct = transmitted;
        }
    } else if (frame.flags.w == 1u) {
        direct = diffuse;
    }
    o.surface = pack_screen_surface(direct, exit_factor, view_depth);
    shaded.out = o;
    return shaded;
}
