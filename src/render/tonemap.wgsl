// Tone mapping and debug views: HDR → display. The operator is the ACES filmic curve as fitted by
// Narkowicz (2015), after an exposure scale. An sRGB target's hardware encodes; a unorm target
// without sRGB gets the sRGB curve here; a float target keeps the tone-mapped values linear.

struct Tonemap {
    // x: exposure; y: mode (0 screen HDR, 1 atlas HDR (rgb/a), 2 stretch false colour, 3 scalar,
    // 4 screen values in [0, 1] without tone mapping); z: scale for modes 2-3; w: letterbox (1 = square)
    params: vec4<f32>,
    // xy: target size in pixels; z: 1 = apply the sRGB curve here (a unorm target without sRGB);
    // w: 1 = over the host's image: pixels without skin are left as they are
    size: vec4<f32>,
    // x: 1 = FXAA on the screen HDR mode (fxaa.wgsl, appended to this file); y, z: its relative
    // and absolute edge thresholds; w: its sub-pixel share
    aa: vec4<f32>,
}
// FXAA is compiled only into the pipeline that draws it (`TonemapPass` makes two from this module):
// without it, the anti-aliasing-off pipeline does not pay for its registers (at 1080p on an H200,
// 0.435 -> 0.318 ms; docs/PERFORMANCE.md, 2026-12-23).
override WITH_FXAA: bool = false;
@group(0) @binding(0) var<uniform> tm: Tonemap;
@group(0) @binding(1) var source: texture_2d<f32>;
@group(0) @binding(2) var source_sampler: sampler;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> VsOut {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var o: VsOut;
    o.clip = vec4<f32>(xy * 2.0 - 1.0, 0.0, 1.0);
    o.uv = vec2<f32>(xy.x, 1.0 - xy.y);
    return o;
}

fn aces(x: vec3<f32>) -> vec3<f32> {
    let a = 2.51;
    let b = 0.03;
    let c = 2.43;
    let d = 0.59;
    let e = 0.14;
    return clamp((x * (a * x + b)) / (x * (c * x + d) + e), vec3<f32>(0.0), vec3<f32>(1.0));
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    var uv = in.uv;
    let mode = u32(tm.params.y);
    if (tm.params.w > 0.5) {
        // Square atlas centred in the frame.
        let side = min(tm.size.x, tm.size.y);
        let px = in.uv * tm.size.xy - 0.5 * (tm.size.xy - vec2<f32>(side));
        uv = px / side;
        if (any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0))) {
            return vec4<f32>(0.0, 0.0, 0.0, 1.0);
        }
    }
    let s = textureSampleLevel(source, source_sampler, uv, 0.0);
    // The screen images' alpha is the model's coverage (0 where the background shows).
    if (tm.size.w > 0.5 && (mode == 0u || mode == 4u) && s.a < 0.5) {
        discard;
    }
    var c: vec3<f32>;
    if (WITH_FXAA && mode == 0u && tm.aa.x > 0.5) {
        c = fxaa(vec2<i32>(floor(in.clip.xy)), tm.aa);
    } else if (mode == 0u) {
        c = aces(s.rgb * tm.params.x);
    } else if (mode == 1u) {
        var rgb = vec3<f32>(0.0);
        // Texels the blurs reached only faintly (far outside the gutter) hold f16 noise over a
        // tiny weight; show the atlas where the weight is meaningful.
        if (s.a > 0.25) {
            rgb = s.rgb / s.a;
        }
        c = aces(rgb * tm.params.x);
    } else if (mode == 2u) {
        // mm per texel along u in red, along v in green, scaled so the nominal texel is 0.5.
        c = vec3<f32>(s.x * tm.params.z, s.y * tm.params.z, 0.0);
    } else if (mode == 3u) {
        c = vec3<f32>(s.r * tm.params.z);
    } else {
        // A screen image of values in [0, 1] shown as they are (the occlusion view).
        c = clamp(s.rgb, vec3<f32>(0.0), vec3<f32>(1.0));
    }
    if (tm.size.z > 0.5) {
        c = srgb_encode(c);
    }
    return vec4<f32>(c, 1.0);
}

// The final image in compute (render::tonemap's compute path): into an Rgba8Unorm image that
// the renderer copies into its own 8-bit output (the sRGB curve applied here). The screen mode
// alone, at the target's size, every pixel written (never over a host's image). Fragment stages
// fill only about 7 Gpix/s on the lent H100s; a compute pass writes what it must at the
// memory's rate.
@group(1) @binding(0) var output_image: texture_storage_2d<rgba8unorm, write>;

@compute @workgroup_size(8, 8)
fn cs_screen(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = vec2<u32>(tm.size.xy);
    if (id.x >= size.x || id.y >= size.y) {
        return;
    }
    let p = vec2<i32>(id.xy);
    let s = textureLoad(source, p, 0);
    var c: vec3<f32>;
    if (WITH_FXAA && tm.aa.x > 0.5) {
        c = fxaa(p, tm.aa);
    } else {
        c = aces(s.rgb * tm.params.x);
    }
    if (tm.size.z > 0.5) {
        c = srgb_encode(c);
    }
    textureStore(output_image, p, vec4<f32>(c, 1.0));
}

// The sRGB transfer function (IEC 61966-2-1), for targets whose format does not apply it.
fn srgb_encode(c: vec3<f32>) -> vec3<f32> {
    let lo = c * 12.92;
    let hi = 1.055 * pow(max(c, vec3<f32>(0.0)), vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, c <= vec3<f32>(0.0031308));
}
