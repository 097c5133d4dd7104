// Screen-space scattering (Jimenez et al. 2009, with the 2015 "follow the surface" rule): the
// light that entered the skin, as seen from the camera, blurred by the profile's Gaussians one at a
// time (Gaussian i = Gaussian i−1 blurred by the variance increment vᵢ − vᵢ₋₁), each separably
// along x then y, in compute. The width of each blur in pixels comes from the profile in mm, the
// view depth and the slope of the surface along the blur direction; taps that leave the surface
// (another object, the background, a step in depth) give the centre's value instead. The weights
// are those of the texture-space chain (blur_kernel.wgsl): integer taps to 4σ, positive, with the
// variance exactly σ².

// The layers the blurs read and write hold a pixel's light and its view depth together, one
// load a tap (Rgba16Uint): x, y, z the bits of the light's r, g, b as f16 (rounded to nearest,
// as the chain's layers are), w the view depth as a 16-bit code over the model's depth range in
// this view (Step.depth; 0: no skin): one load a tap, where the depth in its own texture was a
// second. The model's range over 65 534 codes: the scan's 0.3 m in steps of 5 µm, far below the
// widths the blurs compare depths to.

struct Step {
    // x: sigma (mm); y: direction (0 = x, 1 = y); z: mm per pixel at unit view depth;
    // w: mm per model unit
    params: vec4<f32>,
    // x: the view depth of code 1 (world units); y: the depth a code step stands for; z: the
    // spacing of the taps over σ (skin::kernel::tap_stride_factor; 0: unit taps)
    depth: vec4<f32>,
}

@group(0) @binding(0) var<uniform> step: Step;
@group(0) @binding(1) var src: texture_2d<u32>;
@group(0) @binding(3) var dst: texture_storage_2d<rgba16uint, write>;

// The view depth a code stands for (0: no skin).
fn depth_of(code: u32) -> f32 {
    return select(0.0, step.depth.x + f32(code - 1u) * step.depth.y, code != 0u);
}

// Depth codes past "no skin" (screen_space.rs's DEPTH_CODES sets it).
override DEPTH_CODES: f32;

// The code of view depth z (skin: z > 0).
fn depth_code(z: f32) -> u32 {
    if (z <= 0.0) {
        return 0u;
    }
    return 1u + u32(round(clamp((z - step.depth.x) / step.depth.y, 0.0, DEPTH_CODES)));
}

// A packed texel's light (alpha 1, as the light entering the skin has it).
fn light_of(t: vec4<u32>) -> vec4<f32> {
    return vec4<f32>(unpack2x16float(t.x | (t.y << 16u)), unpack2x16float(t.z).x, 1.0);
}

// Light v rounded to f16, with depth code `code`.
fn packed(v: vec4<f32>, code: u32) -> vec4<u32> {
    let r = stored(v);
    let rg = pack2x16float(r.xy);
    return vec4<u32>(rg & 0xffffu, rg >> 16u, pack2x16float(vec2<f32>(r.z, 0.0)) & 0xffffu, code);
}

@compute @workgroup_size(8, 8)
fn blur(@builtin(global_invocation_id) id: vec3<u32>) {
    let dims = vec2<i32>(textureDimensions(src));
    let p = vec2<i32>(id.xy);
    if (p.x >= dims.x || p.y >= dims.y) {
        return;
    }
    let centre = textureLoad(src, p, 0);
    let code = centre.w;
    // No skin: the texel as it is (the taps of the next blur must find code 0 here, not what
    // an earlier frame left).
    if (code == 0u) {
        textureStore(dst, p, centre);
        return;
    }
    let f_c = light_of(centre);
    let z = depth_of(code);
    let horizontal = step.params.y < 0.5;
    let axis = select(vec2<i32>(0, 1), vec2<i32>(1, 0), horizontal);
    let limit = dims - 1;
    let mm_per_unit = step.params.w;
    let mm_per_px = z * step.params.z;

    // Slope of the surface along the blur: the one-sided difference of smaller size (the other may
    // cross a silhouette), none where neither neighbour is skin.
    let zb = depth_of(textureLoad(src, clamp(p - axis, vec2<i32>(0), limit), 0).w);
    let zf = depth_of(textureLoad(src, clamp(p + axis, vec2<i32>(0), limit), 0).w);
    var dz = 0.0;
    if (zb > 0.0 && zf > 0.0) {
        dz = select(z - zb, zf - z, abs(zf - z) < abs(z - zb));
    } else if (zf > 0.0) {
        dz = zf - z;
    } else if (zb > 0.0) {
        dz = z - zb;
    }
    let slope = dz * mm_per_unit / mm_per_px;
    // mm of surface per pixel along the blur: foreshortening stretches the surface under a pixel.
    let surface_mm_per_px = mm_per_px * sqrt(1.0 + slope * slope);
    let sigma_mm = step.params.x;
    let sigma = sigma_mm / max(surface_mm_per_px, 1e-9);
    if (sigma < 1e-3) {
        textureStore(dst, p, centre);
        return;
    }
    // Taps `stride` pixels apart where the source is smooth over them (Step.depth.z; as
    // skin::kernel::stride_at): the kernel of σ/stride over them has variance σ².
    let stride = i32(max(floor(sigma * step.depth.z), 1.0));
    let sigma_taps = sigma / f32(stride);
    let radius = kernel_radius(sigma_taps);
    // A tap off the plane through the centre (along its slope) by δ mm counts exp(−δ²/2σ²) of its
    // own value and the rest of the centre's: across a step in depth the blur does not carry light
    // between surfaces that only look adjacent.
    let inv2s2 = 0.5 / (sigma_mm * sigma_mm);
    if (radius == 1) {
        let f_minus = follow_surface(p - axis * stride, -stride, z, dz, f_c, limit, mm_per_unit, inv2s2);
        let f_plus = follow_surface(p + axis * stride, stride, z, dz, f_c, limit, mm_per_unit, inv2s2);
        textureStore(dst, p, packed(three_tap_blur(f_minus, f_c, f_plus, sigma_taps), code));
        return;
    }
    var k = kernel_start(sigma_taps, f_c);
    for (var j = 1; j <= radius; j++) {
        let d = j * stride;
        let f_minus = follow_surface(p - axis * d, -d, z, dz, f_c, limit, mm_per_unit, inv2s2);
        let f_plus = follow_surface(p + axis * d, d, z, dz, f_c, limit, mm_per_unit, inv2s2);
        kernel_pair(&k, j, f_minus + f_plus);
    }
    textureStore(dst, p, packed(kernel_result(k, sigma_taps, radius), code));
}

// The value a tap j pixels from the centre contributes (see above); off the image or off the skin
// it is the centre's.
fn follow_surface(
    q: vec2<i32>,
    j: i32,
    z: f32,
    dz: f32,
    f_c: vec4<f32>,
    limit: vec2<i32>,
    mm_per_unit: f32,
    inv2s2: f32,
) -> vec4<f32> {
    if (any(q < vec2<i32>(0)) || any(q > limit)) {
        return f_c;
    }
    let t = textureLoad(src, q, 0);
    if (t.w == 0u) {
        return f_c;
    }
    let off_mm = (depth_of(t.w) - (z + dz * f32(j))) * mm_per_unit;
    let keep = exp(-off_mm * off_mm * inv2s2);
    return mix(f_c, light_of(t), keep);
}

// ---- the blurs' source: the light entering the skin and the view depth, packed ----
// What the composite pass packed per pixel (composite.wgsl, pack_screen_surface); w: f32 bits of
// the view depth.
@group(0) @binding(4) var surface: texture_2d<u32>;
@group(0) @binding(5) var packed_out: texture_storage_2d<rgba16uint, write>;
@group(0) @binding(2) var irradiance: texture_2d<f32>;

@compute @workgroup_size(8, 8)
fn pack_source(@builtin(global_invocation_id) id: vec3<u32>) {
    let dims = vec2<i32>(textureDimensions(surface));
    let p = vec2<i32>(id.xy);
    if (p.x >= dims.x || p.y >= dims.y) {
        return;
    }
    let z = bitcast<f32>(textureLoad(surface, p, 0).w);
    textureStore(packed_out, p, packed(textureLoad(irradiance, p, 0), depth_code(z)));
}

// ---- a layer unpacked for a debug view ----
@group(0) @binding(10) var shown: texture_storage_2d<rgba16float, write>;

@compute @workgroup_size(8, 8)
fn show_layer(@builtin(global_invocation_id) id: vec3<u32>) {
    let dims = vec2<i32>(textureDimensions(src));
    let p = vec2<i32>(id.xy);
    if (p.x >= dims.x || p.y >= dims.y) {
        return;
    }
    textureStore(shown, p, light_of(textureLoad(src, p, 0)));
}

// ---- the weighted sum, and the frame: direct light + Σ wᵢ·Gaussianᵢ × exit factor ----
struct Combine {
    // profiles[k][i].rgb: profile k's weight of Gaussian i
    profiles: array<array<vec4<f32>, 8>, 8>,
    // x: Gaussian count; y: 0 = the frame, 1 = Σ wᵢ·Gaussianᵢ alone (measurement); z: profile count
    count: vec4<u32>,
}
@group(0) @binding(6) var<uniform> combine_params: Combine;
@group(0) @binding(7) var gaussians: texture_2d_array<u32>;
@group(0) @binding(8) var combined: texture_storage_2d<rgba16float, write>;
// The blend of the frame's profiles at each pixel, eight 8-bit weights (composite.wgsl).
@group(0) @binding(9) var profile_blend: texture_2d<u32>;

// Σ wᵢ·Gaussianᵢ at skin pixel p, the weights those of the pixel's blend of profiles.
fn scattered_at(p: vec2<i32>) -> vec3<f32> {
    let packed_blend = textureLoad(profile_blend, p, 0).xy;
    let b0 = unpack4x8unorm(packed_blend.x);
    let b1 = unpack4x8unorm(packed_blend.y);
    var blend = array<f32, 8>(b0.x, b0.y, b0.z, b0.w, b1.x, b1.y, b1.z, b1.w);
    let total = b0.x + b0.y + b0.z + b0.w + b1.x + b1.y + b1.z + b1.w;
    // No blend written (the composite writes one wherever it writes skin): the renderer's own.
    if (total <= 0.0) {
        blend[0] = 1.0;
    }
    let inv_total = select(1.0 / total, 1.0, total <= 0.0);
    var scattered = vec3<f32>(0.0);
    for (var i = 0u; i < combine_params.count.x; i++) {
        var w = vec3<f32>(0.0);
        for (var k = 0u; k < combine_params.count.z; k++) {
            w += blend[k] * inv_total * combine_params.profiles[k][i].rgb;
        }
        scattered += w * light_of(textureLoad(gaussians, p, i32(i), 0)).rgb;
    }
    return scattered;
}

@compute @workgroup_size(8, 8)
fn combine(@builtin(global_invocation_id) id: vec3<u32>) {
    let dims = vec2<i32>(textureDimensions(surface));
    let p = vec2<i32>(id.xy);
    if (p.x >= dims.x || p.y >= dims.y) {
        return;
    }
    let packed = textureLoad(surface, p, 0);
    // Where there is no skin no light entered: nothing is scattered there.
    var scattered = vec3<f32>(0.0);
    if (bitcast<f32>(packed.w) > 0.0) {
        scattered = scattered_at(p);
    }
    if (combine_params.count.y == 1u) {
        textureStore(combined, p, vec4<f32>(scattered, 1.0));
        return;
    }
    let xy = unpack2x16float(packed.x);
    let zw = unpack2x16float(packed.y);
    let direct = vec3<f32>(xy, zw.x);
    let exit_factor = vec3<f32>(zw.y, unpack2x16float(packed.z));
    // Alpha: the model covers this pixel (the composite left a view depth of either sign).
    let covered = select(0.0, 1.0, bitcast<f32>(packed.w) != 0.0);
    textureStore(combined, p, vec4<f32>(direct + scattered * exit_factor, covered));
}
