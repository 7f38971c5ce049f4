//! Per-lane gathers on an adapter: a dependent chain of random 16-byte reads
//! from a storage buffer of vec4u against textureLoad from an rgba32uint
//! texture of the same words (the BVH's access pattern), uniform and
//! workgroup memory; the same chain with a subgroup-uniform index
//! (`from_buffer_uniform`); one chain of 2·STEPS dependent reads of 48-byte
//! entries (a 4-wide BVH entry) against two independent chains of STEPS
//! (`chain_one`, `chain_two`: whether the reads are bound by latency or by
//! throughput). Prints ms per dispatch, best of REPEATS, and
//! 16-byte reads per second (counted per lane).
//! usage: gather_probe [TEXELS_LOG2 = 20] [STEPS = 64] [REPEATS = 5]
use omis::gpu::{AdapterChoice, GpuContext};
use std::time::Instant;
use wgpu::util::DeviceExt;

const SRC: &str = r#"
@group(0) @binding(0) var<storage, read> buf: array<vec4u>;
@group(0) @binding(1) var tex: texture_2d<u32>;
@group(0) @binding(2) var<storage, read_write> out: array<u32>;
@group(0) @binding(3) var<uniform> ubo: array<vec4u, 4096>;
var<workgroup> shared_nodes: array<vec4u, 2048>;
@compute @workgroup_size(8, 8, 1)
fn from_uniform(@builtin(global_invocation_id) g: vec3u) {
    var i = (g.y * 1024u + g.x) * 2654435761u & MASK;
    var acc = 0u;
    for (var s = 0u; s < STEPS; s++) {
        let a = ubo[i];
        let b = ubo[i ^ 1u];
        acc += a.y ^ b.z;
        i = (a.x ^ b.w ^ acc) & MASK;
    }
    out[g.y * 1024u + g.x] = acc;
}
@compute @workgroup_size(8, 8, 1)
fn from_workgroup(@builtin(global_invocation_id) g: vec3u, @builtin(local_invocation_index) li: u32) {
    for (var k = li; k < 2048u; k += 64u) { shared_nodes[k] = buf[k]; }
    workgroupBarrier();
    var i = (g.y * 1024u + g.x) * 2654435761u & MASK;
    var acc = 0u;
    for (var s = 0u; s < STEPS; s++) {
        let a = shared_nodes[i];
        let b = shared_nodes[i ^ 1u];
        acc += a.y ^ b.z;
        i = (a.x ^ b.w ^ acc) & MASK;
    }
    out[g.y * 1024u + g.x] = acc;
}
@compute @workgroup_size(8, 8, 1)
fn from_buffer_2words(@builtin(global_invocation_id) g: vec3u) {
    var i = (g.y * 1024u + g.x) * 2654435761u & MASK;
    var acc = 0u;
    for (var s = 0u; s < STEPS; s++) {
        let a = buf[i].x;
        let b = buf[i ^ 1u].w;
        acc += a;
        i = (a ^ b ^ acc) & MASK;
    }
    out[g.y * 1024u + g.x] = acc;
}
override STEPS: u32 = 64u;
override MASK: u32 = 1023u;
override WLOG: u32 = 10u;
@compute @workgroup_size(8, 8, 1)
fn from_buffer(@builtin(global_invocation_id) g: vec3u) {
    var i = (g.y * 1024u + g.x) * 2654435761u & MASK;
    var acc = 0u;
    for (var s = 0u; s < STEPS; s++) {
        let a = buf[i];
        let b = buf[i ^ 1u];
        acc += a.y ^ b.z;
        i = (a.x ^ b.w ^ acc) & MASK;
    }
    out[g.y * 1024u + g.x] = acc;
}
@compute @workgroup_size(8, 8, 1)
fn from_buffer_uniform(@builtin(global_invocation_id) g: vec3u) {
    var i = subgroupBroadcastFirst((g.y * 1024u + g.x) * 2654435761u & MASK);
    var acc = 0u;
    for (var s = 0u; s < STEPS; s++) {
        let a = buf[i];
        let b = buf[i ^ 1u];
        acc += a.y ^ b.z;
        i = subgroupBroadcastFirst((a.x ^ b.w ^ acc) & MASK);
    }
    out[g.y * 1024u + g.x] = acc + g.x;
}
struct E32 { a: vec4u, b: vec4u, c: vec4u }
@group(0) @binding(5) var<storage, read> ent32: array<E32>;
// One step of a chain through 48-byte entries (a 4-wide BVH entry, read in
// one statement): every word feeds the next index.
fn entry_step(i: u32, acc: ptr<function, u32>) -> u32 {
    let e = ent32[i];
    *acc += e.a.y ^ e.b.z ^ e.c.x ^ e.b.w;
    return (e.a.x ^ e.c.w ^ e.b.y ^ *acc ^ e.a.z ^ e.a.w ^ e.b.x ^ e.c.y ^ e.c.z) & (MASK / 4u);
}
@compute @workgroup_size(8, 8, 1)
fn chain_one(@builtin(global_invocation_id) g: vec3u) {
    var i = (g.y * 1024u + g.x) * 2654435761u & (MASK / 4u);
    var acc = 0u;
    for (var s = 0u; s < 2u * STEPS; s++) { i = entry_step(i, &acc); }
    out[g.y * 1024u + g.x] = acc;
}
@compute @workgroup_size(8, 8, 1)
fn chain_two(@builtin(global_invocation_id) g: vec3u) {
    var i = (g.y * 1024u + g.x) * 2654435761u & (MASK / 4u);
    var j = (g.y * 1024u + g.x) * 1013904223u & (MASK / 4u);
    var acc = 0u;
    var acc2 = 0u;
    for (var s = 0u; s < STEPS; s++) {
        i = entry_step(i, &acc);
        j = entry_step(j, &acc2);
    }
    out[g.y * 1024u + g.x] = acc + acc2;
}
@compute @workgroup_size(8, 8, 1)
fn from_texture(@builtin(global_invocation_id) g: vec3u) {
    var i = (g.y * 1024u + g.x) * 2654435761u & MASK;
    var acc = 0u;
    for (var s = 0u; s < STEPS; s++) {
        let j = i ^ 1u;
        let a = textureLoad(tex, vec2u(i & ((1u << WLOG) - 1u), i >> WLOG), 0);
        let b = textureLoad(tex, vec2u(j & ((1u << WLOG) - 1u), j >> WLOG), 0);
        acc += a.y ^ b.z;
        i = (a.x ^ b.w ^ acc) & MASK;
    }
    out[g.y * 1024u + g.x] = acc;
}
"#;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let lg: u32 = a.get(1).map(|s| s.parse()).transpose()?.unwrap_or(20);
    let steps: u32 = a.get(2).map(|s| s.parse()).transpose()?.unwrap_or(64);
    let reps: usize = a.get(3).map(|s| s.parse()).transpose()?.unwrap_or(5);
    let gpu = GpuContext::new(&AdapterChoice::default())?;
    let d = &gpu.device;
    let n = 1usize << lg;
    let wlog = lg.div_ceil(2).min(13);
    let (w, h) = (1u32 << wlog, (n as u32) >> wlog);
    let mut words = vec![0u32; 4 * n];
    let mut x = 0x12345678u32;
    for v in words.iter_mut() {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        *v = x;
    }
    let buf =
        d.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: bytemuck::cast_slice(&words), usage: wgpu::BufferUsages::STORAGE });
    let tex = d.create_texture_with_data(
        &gpu.queue,
        &wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Uint,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        bytemuck::cast_slice(&words),
    );
    let out = d.create_buffer(&wgpu::BufferDescriptor { label: None, size: 4 * 1024 * 1024, usage: wgpu::BufferUsages::STORAGE, mapped_at_creation: false });
    let module = d.create_shader_module(wgpu::ShaderModuleDescriptor { label: None, source: wgpu::ShaderSource::Wgsl(SRC.into()) });
    let view = tex.create_view(&Default::default());
    let constants = [("STEPS", steps as f64), ("MASK", (n - 1) as f64), ("WLOG", wlog as f64)];
    let ubo = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&{
            let mut u = words.clone();
            u.resize(4 * 4096.max(n), 0);
            u.truncate(4 * 4096);
            u
        }),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    for entry in ["from_buffer", "from_buffer_uniform", "chain_one", "chain_two", "from_buffer_2words", "from_texture", "from_uniform", "from_workgroup"] {
        if (entry == "from_uniform" && n > 4096) || (entry == "from_workgroup" && n > 2048) {
            continue;
        }
        let p = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: None,
            layout: None,
            module: &module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() },
            cache: None,
        });
        let l = p.get_bind_group_layout(0);
        let entries: Vec<wgpu::BindGroupEntry> = if entry == "from_uniform" {
            vec![wgpu::BindGroupEntry { binding: 3, resource: ubo.as_entire_binding() }, wgpu::BindGroupEntry { binding: 2, resource: out.as_entire_binding() }]
        } else if entry.starts_with("chain") {
            vec![wgpu::BindGroupEntry { binding: 5, resource: buf.as_entire_binding() }, wgpu::BindGroupEntry { binding: 2, resource: out.as_entire_binding() }]
        } else if entry != "from_texture" {
            vec![wgpu::BindGroupEntry { binding: 0, resource: buf.as_entire_binding() }, wgpu::BindGroupEntry { binding: 2, resource: out.as_entire_binding() }]
        } else {
            vec![
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&view) },
                wgpu::BindGroupEntry { binding: 2, resource: out.as_entire_binding() },
            ]
        };
        let bg = d.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &l, entries: &entries });
        let mut best = f64::MAX;
        for _ in 0..reps {
            let mut enc = d.create_command_encoder(&Default::default());
            {
                let mut pass = enc.begin_compute_pass(&Default::default());
                pass.set_pipeline(&p);
                pass.set_bind_group(0, &bg, &[]);
                pass.dispatch_workgroups(32, 32, 1);
            }
            let t = Instant::now();
            gpu.queue.submit([enc.finish()]);
            gpu.wait()?;
            best = best.min(t.elapsed().as_secs_f64());
        }
        // 16-byte reads per step: two, or two 48-byte entries for the chains.
        let per_step = if entry.starts_with("chain") { 6.0 } else { 2.0 };
        let reads = 256.0 * 256.0 * steps as f64 * per_step;
        println!("{entry:>12}: {:.2} ms, {:.1} M 16-byte reads/s", best * 1e3, reads / best / 1e6);
    }
    Ok(())
}
