// A material's fields as shading reads them: from the scene arrays, one
// field at a time (on software rasterisers each word read by a per-lane
// index costs per lane, so words never used are not read). Baked geometry
// with few materials has them as literals instead (src/gpu/baked.rs,
// `material_wgsl`).
fn material_base(mi: u32) -> vec3f { return materials_at(mi).base_color.xyz; }
fn material_mrsd(mi: u32) -> vec4f { return materials_at(mi).mrsd; }
fn material_emissive(mi: u32) -> vec3f { return materials_at(mi).emissive.xyz; }
