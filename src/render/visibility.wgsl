// The composite through a visibility buffer: a thin raster pass writes, per pixel, the depth and
// which triangle of which draw is seen there (fs_visibility); then compute shades each pixel
// (cs_texture_space, cs_screen_space) with composite.wgsl's own shading, from the triangle's
// vertices and the pixel's ray instead of the rasteriser's interpolation. The fragment rate of
// the raster pass is spent on one u32 a pixel; the shading runs at the compute rate.
//
// The module is common.wgsl + standard.wgsl + composite.wgsl + this file, after
// `enable primitive_index;` (visibility.rs).

// One draw (visibility::DrawInfo), at a dynamic offset: the raster pass writes its id, the
// compute dispatch of that draw shades the pixels that carry it.
struct DrawInfo {
    first_index: u32,
    base_vertex: i32,
    // The draw's index in the mesh; visibility values are (id + 1) << 24 | triangle.
    id: u32,
    // 1: this dispatch also writes the pixels no triangle covers (the first dispatch of a frame).
    background: u32,
    // rgb: the background colour where no surface is; w: 1 = the environment instead.
    background_color: vec4<f32>,
}

@group(3) @binding(0) var<uniform> draw: DrawInfo;
@group(3) @binding(1) var visibility: texture_2d<u32>;
// gpu_mesh::GpuMesh's buffers: scene::mesh::Vertex as 14 floats, u32 indices, f32 occlusion.
@group(3) @binding(2) var<storage, read> vertex_words: array<f32>;
@group(3) @binding(3) var<storage, read> index_words: array<u32>;
@group(3) @binding(4) var<storage, read> occlusion_words: array<f32>;
// Texture space's output, or screen space's three (composite.wgsl's ScreenSpaceOut).
@group(3) @binding(5) var hdr_out: texture_storage_2d<rgba16float, write>;
@group(3) @binding(6) var irradiance_out: texture_storage_2d<rgba16float, write>;
@group(3) @binding(7) var surface_out: texture_storage_2d<rgba32uint, write>;
@group(3) @binding(8) var profiles_out: texture_storage_2d<rg32uint, write>;

const VERTEX_WORDS: u32 = 14u;
const TRIANGLE_BITS: u32 = 24u;
const TRIANGLE_MASK: u32 = 0xffffffu;

// The visibility value of this draw's triangle `tri` (primitive_index counts from 0 in each draw).
fn visibility_value(tri: u32) -> u32 {
    return ((draw.id + 1u) << TRIANGLE_BITS) | (tri & TRIANGLE_MASK);
}

@fragment
fn fs_visibility(in: VsOut, @builtin(primitive_index) tri: u32) -> @location(0) u32 {
    return visibility_value(tri);
}

// Alpha-masked materials: their holes write neither depth nor visibility (as fs_depth_mask).
@fragment
fn fs_visibility_masked(in: VsOut, @builtin(primitive_index) tri: u32) -> @location(0) u32 {
    var alpha = material.base_color.a;
    if (material.maps.x > 0.5) {
        alpha *= textureSample(albedo_map, material_sampler, in.uv).a;
    }
    if (alpha < material.shading.w) {
        discard;
    }
    return visibility_value(tri);
}

// composite.wgsl's material maps, filtered by the UV derivatives the compute shading computes
// (as the rasteriser takes them; anisotropic filtering follows them on GPUs, while lavapipe's
// anisotropic filter in compute does not: see RenderSettings::anisotropy).
fn material_sample(t: texture_2d<f32>, p: SurfacePoint) -> vec4<f32> {
    return textureSampleGrad(t, material_sampler, p.uv, p.uv_dx, p.uv_dy);
}
struct MeshVertex {
    position: vec3<f32>,
    normal: vec3<f32>,
    tangent: vec4<f32>,
    uv: vec2<f32>,
    atlas_uv: vec2<f32>,
    occlusion: f32,
}

fn mesh_vertex(i: u32) -> MeshVertex {
    let b = i * VERTEX_WORDS;
    let w = &vertex_words;
    var v: MeshVertex;
    v.position = vec3<f32>((*w)[b], (*w)[b + 1u], (*w)[b + 2u]);
    v.normal = vec3<f32>((*w)[b + 3u], (*w)[b + 4u], (*w)[b + 5u]);
    v.tangent = vec4<f32>((*w)[b + 6u], (*w)[b + 7u], (*w)[b + 8u], (*w)[b + 9u]);
    v.uv = vec2<f32>((*w)[b + 10u], (*w)[b + 11u]);
    v.atlas_uv = vec2<f32>((*w)[b + 12u], (*w)[b + 13u]);
    v.occlusion = occlusion_words[i];
    return v;
}

// The pixel's ray in the world: from the near plane toward the far one through the pixel's
// centre (where the rasteriser samples), at an offset of `d` pixels.
struct Ray {
    origin: vec3<f32>,
    dir: vec3<f32>,
}

fn pixel_ray(pixel: vec2<f32>, size: vec2<f32>) -> Ray {
    let ndc = ndc_at(pixel, size);
    let near = frame.inv_view_proj * vec4<f32>(ndc, 0.0, 1.0);
    let far = frame.inv_view_proj * vec4<f32>(ndc, 1.0, 1.0);
    var r: Ray;
    r.origin = near.xyz / near.w;
    r.dir = far.xyz / far.w - r.origin;
    return r;
}

// Barycentric coordinates of where `r` meets the plane of the triangle (p0, p1, p2): exactly
// the rasteriser's perspective-correct weights at that pixel (also outside the triangle, for
// the neighbouring pixels' derivatives).
fn ray_barycentrics(r: Ray, p0: vec3<f32>, p1: vec3<f32>, p2: vec3<f32>) -> vec3<f32> {
    let e1 = p1 - p0;
    let e2 = p2 - p0;
    let n = cross(e1, e2);
    let denom = dot(r.dir, n);
    let t = select(dot(p0 - r.origin, n) / denom, 0.0, abs(denom) < 1e-30);
    let q = r.origin + t * r.dir - p0;
    let nn = max(dot(n, n), 1e-30);
    let b1 = dot(cross(q, e2), n) / nn;
    let b2 = dot(cross(e1, q), n) / nn;
    return vec3<f32>(1.0 - b1 - b2, b1, b2);
}

fn blend3_2(b: vec3<f32>, a: vec2<f32>, c: vec2<f32>, d: vec2<f32>) -> vec2<f32> {
    return b.x * a + b.y * c + b.z * d;
}

// The surface point the rasteriser would have interpolated at `pixel` for triangle `tri` of the
// dispatch's draw.
fn visible_point(pixel: vec2<u32>, tri: u32, size: vec2<f32>) -> SurfacePoint {
    let at = draw.first_index + 3u * tri;
    let i0 = u32(i32(index_words[at]) + draw.base_vertex);
    let i1 = u32(i32(index_words[at + 1u]) + draw.base_vertex);
    let i2 = u32(i32(index_words[at + 2u]) + draw.base_vertex);
    let v0 = mesh_vertex(i0);
    let v1 = mesh_vertex(i1);
    let v2 = mesh_vertex(i2);
    let w0 = world_position(v0.position);
    let w1 = world_position(v1.position);
    let w2 = world_position(v2.position);
    let centre = vec2<f32>(pixel) + 0.5;
    let r = pixel_ray(centre, size);
    let b = ray_barycentrics(r, w0, w1, w2);
    // The UV's derivatives as the rasteriser takes them for implicit filtering: per 2×2 quad,
    // from its top-left pixel to the next one across and down, on this triangle's plane
    // (the quad's helper lanes extrapolate the same triangle).
    let quad = vec2<f32>(pixel & vec2<u32>(~1u)) + 0.5;
    let bq = ray_barycentrics(pixel_ray(quad, size), w0, w1, w2);
    let bx = ray_barycentrics(pixel_ray(quad + vec2<f32>(1.0, 0.0), size), w0, w1, w2);
    let by = ray_barycentrics(pixel_ray(quad + vec2<f32>(0.0, 1.0), size), w0, w1, w2);
    var p: SurfacePoint;
    p.world = b.x * w0 + b.y * w1 + b.z * w2;
    p.normal = b.x * world_direction(v0.normal) + b.y * world_direction(v1.normal)
        + b.z * world_direction(v2.normal);
    let t = b.x * v0.tangent + b.y * v1.tangent + b.z * v2.tangent;
    p.tangent = vec4<f32>(world_direction(t.xyz), t.w);
    p.uv = blend3_2(b, v0.uv, v1.uv, v2.uv);
    let uv_quad = blend3_2(bq, v0.uv, v1.uv, v2.uv);
    p.uv_dx = blend3_2(bx, v0.uv, v1.uv, v2.uv) - uv_quad;
    p.uv_dy = blend3_2(by, v0.uv, v1.uv, v2.uv) - uv_quad;
    p.atlas_uv = blend3_2(b, v0.atlas_uv, v1.atlas_uv, v2.atlas_uv);
    p.view_depth = (frame.view_proj * vec4<f32>(p.world, 1.0)).w;
    p.occlusion = b.x * v0.occlusion + b.y * v1.occlusion + b.z * v2.occlusion;
    p.plane = cross(w1 - w0, w2 - w0);
    // Counter-clockwise on the screen (wgpu's default front face) is the side the plane's
    // normal points to: the camera sees the front where the ray runs against it.
    p.front = dot(r.dir, p.plane) < 0.0;
    return p;
}

// What the pixel shows, for this dispatch: 0 another draw's (or the pixel is outside the image),
// 1 this draw's triangle, 2 nothing (the background, written by the frame's first dispatch).
struct Claim {
    kind: u32,
    tri: u32,
}

fn claim(pixel: vec2<u32>) -> Claim {
    var c: Claim;
    let dims = textureDimensions(visibility);
    if (pixel.x >= dims.x || pixel.y >= dims.y) {
        c.kind = 0u;
        return c;
    }
    let v = textureLoad(visibility, pixel, 0).r;
    c.tri = v & TRIANGLE_MASK;
    if (v == 0u) {
        c.kind = select(0u, 2u, draw.background == 1u);
    } else if ((v >> TRIANGLE_BITS) == draw.id + 1u) {
        c.kind = 1u;
    } else {
        c.kind = 0u;
    }
    return c;
}

// Normalised device coordinates of a point of the image, in pixels (x right, y down).
fn ndc_at(pixel: vec2<f32>, size: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(pixel.x / size.x * 2.0 - 1.0, 1.0 - pixel.y / size.y * 2.0);
}

fn pixel_ndc(pixel: vec2<u32>, size: vec2<f32>) -> vec2<f32> {
    return ndc_at(vec2<f32>(pixel) + 0.5, size);
}

@compute @workgroup_size(8, 8)
fn cs_texture_space(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = claim(id.xy);
    if (c.kind == 0u) {
        return;
    }
    let size = vec2<f32>(textureDimensions(visibility));
    // The background (and a masked-out hole, as the raster composite's discard leaves it): the
    // clear colour with no coverage, or the environment.
    var color = vec4<f32>(draw.background_color.rgb, 0.0);
    if (c.kind == 1u) {
        let shaded = shade_texture_space(visible_point(id.xy, c.tri, size));
        if (!shaded.masked) {
            color = shaded.color;
        }
    } else if (draw.background_color.w > 0.5) {
        color = vec4<f32>(background_radiance(pixel_ndc(id.xy, size)), 0.0);
    }
    textureStore(hdr_out, id.xy, color);
}

@compute @workgroup_size(8, 8)
fn cs_screen_space(@builtin(global_invocation_id) id: vec3<u32>) {
    let c = claim(id.xy);
    if (c.kind == 0u) {
        return;
    }
    let size = vec2<f32>(textureDimensions(visibility));
    // The cleared targets of the raster composite (screen_space::packed_background), or the
    // environment's background.
    var o: ScreenSpaceOut;
    o.irradiance = vec4<f32>(0.0, 0.0, 0.0, 1.0);
    o.surface = pack_screen_surface(draw.background_color.rgb, vec3<f32>(0.0), 0.0);
    o.profiles = vec2<u32>(0u);
    if (c.kind == 1u) {
        let shaded = shade_screen_space(visible_point(id.xy, c.tri, size));
        if (!shaded.masked) {
            o = shaded.out;
        }
    } else if (draw.background_color.w > 0.5) {
        o.surface = pack_screen_surface(background_radiance(pixel_ndc(id.xy, size)), vec3<f32>(0.0), 0.0);
    }
    textureStore(irradiance_out, id.xy, o.irradiance);
    textureStore(surface_out, id.xy, o.surface);
    textureStore(profiles_out, id.xy, vec4<u32>(o.profiles, 0u, 0u));
}
