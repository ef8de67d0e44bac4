// pathreel's one scene shader: Lambert lighting with ambient, a procedural ground grid, and unlit
// lines. The vertex colour's alpha selects the material: 1 lit, 2 ground with grid, 0 unlit.

struct Camera {
    view_proj: mat4x4<f32>,
    // xyz: direction towards the light (unit); w: ambient share.
    light: vec4<f32>,
    // x: grid cell size (m); y: grid line width (m); z: how dark a grid line is.
    grid: vec4<f32>,
    // xy: where the grid's lines cross (the map's lower-left corner, m).
    grid_origin: vec4<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = camera.view_proj * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal;
    out.colour = v.colour;
    return out;
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let material = in.colour.a;
    var base = in.colour.rgb;
    if (material < 0.5) {
        return vec4<f32>(base, 1.0);
    }
    if (material > 1.5) {
        // Grid lines, anti-aliased by their screen-space footprint.
        let cell = camera.grid.x;
        let half_width = camera.grid.y * 0.5;
        let p = (in.world.xy - camera.grid_origin.xy) / cell;
        let distance_to_line = abs(p - round(p)) * cell;
        let footprint = max(fwidth(in.world.xy), vec2<f32>(1e-4));
        let coverage = 1.0 - smoothstep(vec2<f32>(half_width), vec2<f32>(half_width) + footprint, distance_to_line);
        let line = max(coverage.x, coverage.y);
        base = mix(base, base * camera.grid.z, line);
    }
    var n = normalize(in.normal);
    if (!front) {
        n = -n;
    }
    let ambient = camera.light.w;
    let diffuse = max(dot(n, camera.light.xyz), 0.0);
    return vec4<f32>(base * (ambient + (1.0 - ambient) * diffuse), 1.0);
}
