// No punctual lights (the variant's `punctual` is off; twin of
// shaders/punctual.wgsl): nothing to declare, as the generated
// `delta_lights` (src/gpu/compose.rs) calls only the light types that are on.
