// pathreel's one scene shader: Lambert lighting with ambient, a procedural ground grid, and unlit
// lines. The vertex colour's alpha selects the material: 1 lit, 2 ground with grid, 0 unlit
// (`fs_main`; `fs_lit` is the same without the grid, for draws that hold no ground).
// `fs_translucent` draws unlit lines whose normal's x is their opacity (blended over what is
// there: MPPI's sampled trajectories). `vs_shadow` draws a shadow map's casters; `fs_shade` darkens the ground under a shade patch
// by the shadow maps (see src/render/shadow.rs).

struct Camera {
    view_proj: mat4x4<f32>,
    // xyz: direction towards the light (unit); w: ambient share.
    light: vec4<f32>,
    // x: grid cell size (m); y: grid line width (m); z: how dark a grid line is.
    grid: vec4<f32>,
    // xy: where the grid's lines cross (the map's lower-left corner, m).
    grid_origin: vec4<f32>,
    // xyz: where the camera is (m).
    eye: vec4<f32>,
};

@group(0) @binding(0) var<uniform> camera: Camera;

struct Shadow {
    // World to the walls' and the robots' shadow maps (x, y: -1..1 across; z: depth 0..1).
    walls_light: mat4x4<f32>,
    robots_light: mat4x4<f32>,
    // x: what the ground keeps of its colour in full shadow.
    params: vec4<f32>,
};

@group(1) @binding(0) var walls_shadow: texture_depth_2d;
@group(1) @binding(1) var robots_shadow: texture_depth_2d;
@group(1) @binding(2) var shadow_sampler: sampler_comparison;
@group(1) @binding(3) var<uniform> shadow: Shadow;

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

// Writes nothing of colour (its pipeline masks it): a map panel's world's depth alone, over
// its colour copied in from the backdrop.
@fragment
fn fs_depth_only(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(0.0, 0.0, 0.0, 1.0);
}

@fragment
fn fs_translucent(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(in.colour.rgb, in.normal.x);
}

// Lambert lighting with ambient; a back face is lit as seen (its normal turned round).
fn lambert(in: VertexOut, front: bool, base: vec3<f32>) -> vec4<f32> {
    var n = normalize(in.normal);
    if (!front) {
        n = -n;
    }
    let ambient = camera.light.w;
    let diffuse = max(dot(n, camera.light.xyz), 0.0);
    return vec4<f32>(base * (ambient + (1.0 - ambient) * diffuse), 1.0);
}

// Every material but the ground's grid, which a CPU adapter would work out for every pixel
// whatever its material (both sides of a branch run there): for what is drawn without the ground.
@fragment
fn fs_lit(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    if (in.colour.a < 0.5) {
        return vec4<f32>(in.colour.rgb, 1.0);
    }
    return lambert(in, front, in.colour.rgb);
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
    return lambert(in, front, base);
}

// A shadow map's caster: its position in the sun's view (the camera slot holds the sun's).
@vertex
fn vs_shadow(v: VertexIn) -> @builtin(position) vec4<f32> {
    return camera.view_proj * vec4<f32>(v.position, 1.0);
}

// How much of the sun reaches `world` by one shadow map: 1 lit, 0 in shadow, filtered between
// the four nearest texels, so that an edge fades over a texel.
fn light_through(map: texture_depth_2d, light: mat4x4<f32>, world: vec3<f32>) -> f32 {
    let c = light * vec4<f32>(world, 1.0);
    let uv = vec2<f32>(c.x * 0.5 + 0.5, 0.5 - c.y * 0.5);
    let lit = textureSampleCompareLevel(map, shadow_sampler, uv, c.z);
    let inside = all(uv >= vec2<f32>(0.0)) && all(uv <= vec2<f32>(1.0)) && c.z <= 1.0;
    return select(1.0, lit, inside);
}

// A shade patch: lies a little above the ground; what it shades is the ground seen through
// it, where the camera's ray through it meets z = 0. Its colour multiplies what is drawn.
@fragment
fn fs_shade(in: VertexOut) -> @location(0) vec4<f32> {
    let eye = camera.eye.xyz;
    let along = eye.z / max(eye.z - in.world.z, 1e-4);
    let ground = vec3<f32>((eye + (in.world - eye) * along).xy, 0.0);
    let walls = light_through(walls_shadow, shadow.walls_light, ground);
    let robots = light_through(robots_shadow, shadow.robots_light, ground);
    let keep = mix(shadow.params.x, 1.0, min(walls, robots));
    return vec4<f32>(keep, keep, keep, 1.0);
}
