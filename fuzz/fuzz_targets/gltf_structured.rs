//! Well-formed GLB containers around hostile numbers: the fuzzer picks accessor offsets, counts,
//! strides, component types, sparse parts, index values, primitive modes, node transforms and an
//! embedded image, so the reader's bounds logic is reached instead of the JSON parser's errors.
#![no_main]
#[path = "common.rs"]
mod common;

use arbitrary::Arbitrary;
use serde_json::{Value, json};

#[derive(Arbitrary, Debug)]
struct Accessor {
    view: u8,
    offset: u16,
    count: u16,
    component: u8,
    kind: u8,
    normalized: bool,
    sparse: Option<(u8, u8, u16, u16)>,
}

#[derive(Arbitrary, Debug)]
struct View {
    offset: u16,
    length: u16,
    stride: Option<u8>,
}

#[derive(Arbitrary, Debug)]
struct Input {
    views: Vec<View>,
    position: Accessor,
    normal: Option<Accessor>,
    tangent: Option<Accessor>,
    uv: Option<Accessor>,
    indices: Option<Accessor>,
    mode: u8,
    matrix: Option<[f32; 16]>,
    scale: Option<[f32; 3]>,
    children: Vec<u8>,
    image_view: Option<u8>,
    image_mime: bool,
    declared_length: Option<u16>,
    bin: Vec<u8>,
}

const COMPONENTS: [u64; 6] = [5120, 5121, 5122, 5123, 5125, 5126];
const KINDS: [&str; 7] = ["SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"];

fn accessor(a: &Accessor, views: usize) -> Value {
    let mut v = json!({
        "componentType": COMPONENTS[a.component as usize % COMPONENTS.len()],
        "count": a.count,
        "type": KINDS[a.kind as usize % KINDS.len()],
        "normalized": a.normalized,
    });
    if views > 0 && a.view as usize % 8 != 7 {
        v["bufferView"] = json!(a.view as usize % views);
        v["byteOffset"] = json!(a.offset);
    }
    if let Some((iv, vv, count, offset)) = a.sparse
        && views > 0
    {
        v["sparse"] = json!({
            "count": count,
            "indices": { "bufferView": iv as usize % views, "byteOffset": offset,
                         "componentType": ([5121, 5123, 5125][iv as usize % 3]) },
            "values": { "bufferView": vv as usize % views },
        });
    }
    v
}

libfuzzer_sys::fuzz_target!(|input: Input| {
    let bin_len = input.bin.len();
    let views: Vec<Value> = input
        .views
        .iter()
        .take(6)
        .map(|v| {
            let mut j = json!({ "buffer": 0, "byteOffset": v.offset, "byteLength": v.length });
            // Validation takes strides of 4 to 252 in steps of 4; inside that range they may still
            // be shorter than an element.
            if let Some(s) = v.stride {
                j["byteStride"] = json!(4 + (s as usize % 63) * 4);
            }
            j
        })
        .collect();
    let n = views.len();
    let mut accessors = vec![accessor(&input.position, n)];
    // glTF requires min and max on POSITION; without them every document fails validation.
    accessors[0]["min"] = json!([-1.0, -1.0, -1.0]);
    accessors[0]["max"] = json!([1.0, 1.0, 1.0]);
    let mut attributes = json!({ "POSITION": 0 });
    for (name, a) in [("NORMAL", &input.normal), ("TANGENT", &input.tangent), ("TEXCOORD_0", &input.uv)] {
        if let Some(a) = a {
            attributes[name] = json!(accessors.len());
            accessors.push(accessor(a, n));
        }
    }
    let mut primitive = json!({ "attributes": attributes, "mode": input.mode % 8, "material": 0 });
    if let Some(a) = &input.indices {
        primitive["indices"] = json!(accessors.len());
        accessors.push(accessor(a, n));
    }
    let mut node = json!({ "mesh": 0 });
    if let Some(m) = input.matrix {
        node["matrix"] = json!(m.map(|x| if x.is_finite() { x as f64 } else { 1e30 }));
    } else if let Some(s) = input.scale {
        node["scale"] = json!(s.map(|x| if x.is_finite() { x as f64 } else { 0.0 }));
    }
    let mut nodes = vec![node];
    let children: Vec<usize> = input.children.iter().take(4).map(|&c| c as usize % 4).collect();
    for _ in 0..children.len() {
        nodes.push(json!({ "mesh": 0 }));
    }
    if !children.is_empty() {
        // Indices are taken modulo the node count; a child may be the node itself (a cycle).
        nodes[0]["children"] = json!(children.iter().map(|c| c % nodes.len()).collect::<Vec<_>>());
    }
    let mut doc = json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": nodes,
        "meshes": [{ "primitives": [primitive] }],
        "accessors": accessors,
        "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } } }],
        "buffers": [{ "byteLength": input.declared_length.map_or(bin_len, |l| l as usize) }],
    });
    if n > 0 {
        doc["bufferViews"] = json!(views);
    }
    if let Some(iv) = input.image_view
        && n > 0
    {
        let mut image = json!({ "bufferView": iv as usize % n });
        if input.image_mime {
            image["mimeType"] = json!("image/png");
        }
        doc["images"] = json!([image]);
        doc["textures"] = json!([{ "source": 0 }]);
    } else {
        doc["materials"] = json!([{}]);
    }
    let json_bytes = {
        let mut j = serde_json::to_vec(&doc).unwrap();
        while j.len() % 4 != 0 {
            j.push(b' ');
        }
        j
    };
    let mut bin = input.bin;
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut glb = Vec::with_capacity(total);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    glb.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"JSON");
    glb.extend_from_slice(&json_bytes);
    glb.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    glb.extend_from_slice(b"BIN\0");
    glb.extend_from_slice(&bin);
    common::load("fuzz.glb", &glb);
});
