// What this adapter's memory paths reach (ceilings.rs): kernels that do nothing but one kind of
// memory traffic over a size² grid, one texel per invocation, timed by timestamp queries.

@group(0) @binding(0) var out_rgba16f: texture_storage_2d<rgba16float, write>;
@group(0) @binding(1) var out_rgba32f: texture_storage_2d<rgba32float, write>;
@group(0) @binding(2) var out_r32f: texture_storage_2d<r32float, write>;
@group(0) @binding(3) var src_rgba16f: texture_2d<f32>;
@group(0) @binding(4) var<storage, read> src_words: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> dst_words: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> atomic_words: array<atomic<u32>>;

override SIZE: u32 = 2048u;
// Loads a texel of `taps_rgba16f` makes along x (the blur's one-dimensional taps).
override TAPS: i32 = 16;

fn value(id: vec2<u32>) -> vec4<f32> {
    return vec4<f32>(f32(id.x), f32(id.y), 0.5, 1.0);
}

@compute @workgroup_size(8, 8)
fn write_rgba16f(@builtin(global_invocation_id) id: vec3<u32>) {
    textureStore(out_rgba16f, id.xy, value(id.xy));
}

@compute @workgroup_size(8, 8)
fn write_rgba32f(@builtin(global_invocation_id) id: vec3<u32>) {
    textureStore(out_rgba32f, id.xy, value(id.xy));
}

@compute @workgroup_size(8, 8)
fn write_r32f(@builtin(global_invocation_id) id: vec3<u32>) {
    textureStore(out_r32f, id.xy, value(id.xy));
}

// Four texels (2 × 2) an invocation, a quarter of the invocations: whether the rate above is
// the invocations' or the stores'.
@compute @workgroup_size(8, 8)
fn write_rgba16f_quad(@builtin(global_invocation_id) id: vec3<u32>) {
    let q = 2u * id.xy;
    textureStore(out_rgba16f, q, value(q));
    textureStore(out_rgba16f, q + vec2<u32>(1u, 0u), value(q));
    textureStore(out_rgba16f, q + vec2<u32>(0u, 1u), value(q));
    textureStore(out_rgba16f, q + vec2<u32>(1u, 1u), value(q));
}

// A texel loaded and stored (an Rgba16Float layer copied through the shader).
@compute @workgroup_size(8, 8)
fn copy_rgba16f(@builtin(global_invocation_id) id: vec3<u32>) {
    textureStore(out_rgba16f, id.xy, textureLoad(src_rgba16f, id.xy, 0));
}

// TAPS loads along x per texel (neighbours: cache hits after the first), summed and stored: the
// rate of a blur's taps when nothing else limits it.
@compute @workgroup_size(8, 8)
fn taps_rgba16f(@builtin(global_invocation_id) id: vec3<u32>) {
    let p = vec2<i32>(id.xy);
    var sum = vec4<f32>(0.0);
    for (var j = 0; j < TAPS; j++) {
        sum += textureLoad(src_rgba16f, vec2<i32>(min(p.x + j - TAPS / 2, i32(SIZE) - 1), p.y), 0);
    }
    textureStore(out_rgba16f, id.xy, sum);
}

// The same taps read from a storage buffer (vec4<f32> words, row by row: the half-resolution
// blurs' layout), summed and written as a word.
@compute @workgroup_size(8, 8)
fn taps_words(@builtin(global_invocation_id) id: vec3<u32>) {
    let p = vec2<i32>(id.xy);
    var sum = vec4<f32>(0.0);
    for (var j = 0; j < TAPS; j++) {
        let x = clamp(p.x + j - TAPS / 2, 0, i32(SIZE) - 1);
        sum += src_words[u32(p.y) * SIZE + u32(x)];
    }
    dst_words[u32(p.y) * SIZE + u32(p.x)] = sum;
}

// A word and an Rgba16Float texel written a texel (a half-resolution v step keeps its words and
// publishes its layer: gaussian_chain/half_words.wgsl).
@compute @workgroup_size(8, 8)
fn write_word_and_rgba16f(@builtin(global_invocation_id) id: vec3<u32>) {
    let v = value(id.xy);
    dst_words[id.y * SIZE + id.x] = v;
    textureStore(out_rgba16f, id.xy, v);
}

// vec4<f32> read and written through storage buffers.
@compute @workgroup_size(64)
fn copy_words(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) n: vec3<u32>) {
    let i = id.y * n.x * 64u + id.x;
    if (i < SIZE * SIZE) {
        dst_words[i] = src_words[i];
    }
}

@compute @workgroup_size(64)
fn write_words(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) n: vec3<u32>) {
    let i = id.y * n.x * 64u + id.x;
    if (i < SIZE * SIZE) {
        dst_words[i] = vec4<f32>(f32(i), 0.0, 0.5, 1.0);
    }
}

// Four words an invocation (consecutive runs of a quarter of the words each), a quarter of the
// invocations.
@compute @workgroup_size(64)
fn write_words_quad(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) n: vec3<u32>) {
    let i = id.y * n.x * 64u + id.x;
    let quarter = SIZE * SIZE / 4u;
    if (i < quarter) {
        for (var k = 0u; k < 4u; k++) {
            dst_words[i + k * quarter] = vec4<f32>(f32(i), 0.0, 0.5, 1.0);
        }
    }
}

// One atomicMax a word (as the compute rasteriser keeps the nearest depth), no two on one word.
@compute @workgroup_size(64)
fn atomic_words_max(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) n: vec3<u32>) {
    let i = id.y * n.x * 64u + id.x;
    if (i < SIZE * SIZE) {
        atomicMax(&atomic_words[i], i * 2654435761u);
    }
}

// The fill rate of a fragment shader writing Rgba16Float: a full-screen triangle.
@vertex
fn vs_fill(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_fill(@builtin(position) p: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(p.xy, 0.5, 1.0);
}
