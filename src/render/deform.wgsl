// Skinning and morphing in compute, every frame the mesh moves, by the formulas of glTF 2.0
// (§3.7.2.1 morph targets, §3.7.3 skins), as scene::animation::Rig::deform computes them on the CPU:
//   p' = Σ_i w_i · M_i · (p + Σ_k m_k Δp_k)
//   n' = normalize(Σ_i w_i · N_i · (n + Σ_k m_k Δn_k)),  N_i = the inverse transpose of M_i's 3×3
//   t' = normalize(Σ_i w_i · L_i · (t + Σ_k m_k Δt_k)),  L_i = M_i's 3×3, handedness kept
// (flipped where det(Σ_i w_i L_i) < 0). A primitive without a skin has one matrix, its node's. One dispatch
// per moving primitive; it writes the drawn vertex buffer in place.

struct Params {
    // first vertex in the drawn vertex buffer (and in `rest`: the same order), vertex count,
    // first matrix of this primitive in `joints`, 1 = skinned (influences) / 0 = one matrix
    vertices: vec4<u32>,
    // first delta in `deltas`, morph target count, first weight in `morph_weights`, first
    // influence in `influences` (skinned only)
    morphs: vec4<u32>,
}

struct Joint {
    m: mat4x4<f32>,
    // the inverse transpose of m's 3×3, columns (w unused)
    n0: vec4<f32>,
    n1: vec4<f32>,
    n2: vec4<f32>,
}

struct Influence {
    joints0: vec4<u32>,
    joints1: vec4<u32>,
    weights0: vec4<f32>,
    weights1: vec4<f32>,
}

// A vertex is 14 floats: position 3, normal 3, tangent 4, uv 2, atlas uv 2 (scene::mesh::Vertex).
const STRIDE: u32 = 14u;

@group(0) @binding(0) var<uniform> params: Params;
// The bind shapes, mesh-local, laid out as the drawn buffer (vertices that never move are unread).
@group(0) @binding(1) var<storage, read> rest: array<f32>;
@group(0) @binding(2) var<storage, read> influences: array<Influence>;
// Per target and vertex, three: Δposition, Δnormal, Δtangent (w unused).
@group(0) @binding(3) var<storage, read> deltas: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> morph_weights: array<f32>;
@group(0) @binding(5) var<storage, read> joints: array<Joint>;
@group(0) @binding(6) var<storage, read_write> drawn: array<f32>;

fn load3(o: u32) -> vec3<f32> {
    return vec3<f32>(rest[o], rest[o + 1u], rest[o + 2u]);
}

fn store3(o: u32, v: vec3<f32>) {
    drawn[o] = v.x;
    drawn[o + 1u] = v.y;
    drawn[o + 2u] = v.z;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let v = id.x;
    if (v >= params.vertices.y) {
        return;
    }
    let o = (params.vertices.x + v) * STRIDE;
    var p = load3(o);
    var n = load3(o + 3u);
    var t = load3(o + 6u);
    let handedness = rest[o + 9u];
    let count = params.vertices.y;
    for (var k = 0u; k < params.morphs.y; k++) {
        let m = morph_weights[params.morphs.z + k];
        if (m != 0.0) {
            let d = params.morphs.x + (k * count + v) * 3u;
            p += m * deltas[d].xyz;
            n += m * deltas[d + 1u].xyz;
            t += m * deltas[d + 2u].xyz;
        }
    }
    var p_out = vec3<f32>(0.0);
    var n_out = vec3<f32>(0.0);
    var t_out = vec3<f32>(0.0);
    // The blended 3×3, whose determinant says whether the handedness flips.
    var linear = mat3x3<f32>(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    let first = params.vertices.z;
    if (params.vertices.w == 0u) {
        let j = joints[first];
        linear = mat3x3<f32>(j.m[0].xyz, j.m[1].xyz, j.m[2].xyz);
        p_out = (j.m * vec4<f32>(p, 1.0)).xyz;
        n_out = mat3x3<f32>(j.n0.xyz, j.n1.xyz, j.n2.xyz) * n;
        t_out = linear * t;
    } else {
        let inf = influences[params.morphs.w + v];
        for (var s = 0u; s < 8u; s++) {
            var w: f32;
            var index: u32;
            if (s < 4u) {
                w = inf.weights0[s];
                index = inf.joints0[s];
            } else {
                w = inf.weights1[s - 4u];
                index = inf.joints1[s - 4u];
            }
            if (w != 0.0) {
                let j = joints[first + index];
                let l = mat3x3<f32>(j.m[0].xyz, j.m[1].xyz, j.m[2].xyz);
                linear += l * w;
                p_out += w * (j.m * vec4<f32>(p, 1.0)).xyz;
                n_out += w * (mat3x3<f32>(j.n0.xyz, j.n1.xyz, j.n2.xyz) * n);
                t_out += w * (l * t);
            }
        }
    }
    store3(o, p_out);
    let nl = length(n_out);
    let n_unit = select(vec3<f32>(0.0, 0.0, 1.0), n_out / nl, nl > 0.0);
    store3(o + 3u, n_unit);
    let tl = length(t_out);
    store3(o + 6u, select(vec3<f32>(1.0, 0.0, 0.0), t_out / tl, tl > 0.0));
    drawn[o + 9u] = select(handedness, -handedness, determinant(linear) < 0.0);
}
