//! Foxglove's well-known message types as JSON, with JSON Schemas of the fields written.
//! See <https://docs.foxglove.dev/docs/visualization/message-schemas/introduction>.

use mpcgen_runtime::sim::BoatParams;
use serde_json::{Value, json};

use crate::sim::LogRow;

/// A pose in the `world` frame: position (m) and orientation quaternion `[x, y, z, w]`.
pub struct Pose {
    /// Frame the pose names (`drone`, `boat`).
    pub frame: &'static str,
    /// Position (m).
    pub position: [f64; 3],
    /// Orientation (x, y, z, w).
    pub orientation: [f64; 4],
}

/// The quaternion of roll φ, pitch θ, yaw ψ (Z-Y-X order).
fn quaternion(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
    let (sr, cr) = (roll / 2.0).sin_cos();
    let (sp, cp) = (pitch / 2.0).sin_cos();
    let (sy, cy) = (yaw / 2.0).sin_cos();
    [
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ]
}

/// The drone's true pose.
pub fn drone_pose(r: &LogRow) -> Pose {
    Pose {
        frame: "drone",
        position: r.drone,
        orientation: quaternion(r.attitude[0], r.attitude[1], r.attitude[2]),
    }
}

/// The boat's true pose at the deck surface (the drone's height less its height above deck).
pub fn boat_pose(r: &LogRow) -> Pose {
    Pose {
        frame: "boat",
        position: [r.boat[0], r.boat[1], r.drone[2] - r.height_above_deck],
        orientation: quaternion(0.0, 0.0, r.boat_heading),
    }
}

/// Foxglove `Time` of `t` seconds.
pub fn time(t: f64) -> Value {
    let ns = (t.max(0.0) * 1e9).round() as u64;
    json!({ "sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000 })
}

fn pose_json(p: &Pose, dz: f64) -> Value {
    let [x, y, z] = p.position;
    let [qx, qy, qz, qw] = p.orientation;
    json!({
        "position": { "x": x, "y": y, "z": z + dz },
        "orientation": { "x": qx, "y": qy, "z": qz, "w": qw },
    })
}

/// A `foxglove.PoseInFrame` in `world`.
pub fn pose_message(t: f64, p: &Pose) -> Value {
    json!({ "timestamp": time(t), "frame_id": "world", "pose": pose_json(p, 0.0) })
}

/// A `foxglove.FrameTransforms`: `world → drone` and `world → boat`.
pub fn transforms(t: f64, drone: &Pose, boat: &Pose) -> Value {
    let tf = |p: &Pose| {
        let pose = pose_json(p, 0.0);
        json!({
            "timestamp": time(t),
            "parent_frame_id": "world",
            "child_frame_id": p.frame,
            "translation": pose["position"],
            "rotation": pose["orientation"],
        })
    };
    json!({ "transforms": [tf(drone), tf(boat)] })
}

/// A box entity of the scene in `world`.
fn cube(t: f64, id: &str, p: &Pose, dz: f64, size: [f64; 3], rgba: [f64; 4]) -> Value {
    json!({
        "timestamp": time(t),
        "frame_id": "world",
        "id": id,
        "lifetime": { "sec": 0, "nsec": 0 },
        "frame_locked": false,
        "metadata": [],
        "arrows": [], "spheres": [], "cylinders": [], "lines": [], "triangles": [],
        "texts": [], "models": [],
        "cubes": [{
            "pose": pose_json(p, dz),
            "size": { "x": size[0], "y": size[1], "z": size[2] },
            "color": { "r": rgba[0], "g": rgba[1], "b": rgba[2], "a": rgba[3] },
        }],
    })
}

/// A `foxglove.SceneUpdate`: the stern deck and the landing platform (at the default sizes of
/// the simulated boat) and the drone.
pub fn scene(t: f64, drone: &Pose, boat: &Pose) -> Value {
    let b = BoatParams::default();
    let (deck, pad) = (2.0 * b.deck_half_size, 2.0 * b.platform_half_size);
    json!({
        "deletions": [],
        "entities": [
            cube(t, "deck", boat, -0.05, [deck, deck, 0.1], [0.55, 0.55, 0.6, 1.0]),
            cube(t, "platform", boat, 0.005, [pad, pad, 0.01], [1.0, 0.55, 0.0, 1.0]),
            cube(t, "drone", drone, 0.0, [0.5, 0.5, 0.12], [0.1, 0.4, 1.0, 1.0]),
        ],
    })
}

/// A `foxglove.SceneUpdate` with the horizontal plan as a line strip: the boat's position plus
/// each stage's planned relative position, at the deck surface.
pub fn plan(t: f64, boat: &Pose, relative: &[[f64; 2]]) -> Value {
    let [bx, by, bz] = boat.position;
    let points: Vec<Value> = relative
        .iter()
        .map(|r| json!({ "x": bx + r[0], "y": by + r[1], "z": bz }))
        .collect();
    let origin = Pose {
        frame: "world",
        position: [0.0; 3],
        orientation: [0.0, 0.0, 0.0, 1.0],
    };
    let line = json!({
        "type": 0,
        "pose": pose_json(&origin, 0.0),
        "thickness": 0.05,
        "scale_invariant": false,
        "points": points,
        "color": { "r": 0.1, "g": 0.8, "b": 0.2, "a": 1.0 },
        "colors": [],
        "indices": [],
    });
    let mut entity = cube(t, "horizontal_plan", &origin, 0.0, [0.0; 3], [0.0; 4]);
    entity["cubes"] = json!([]);
    entity["lines"] = json!([line]);
    json!({ "deletions": [], "entities": [entity] })
}

fn number() -> Value {
    json!({ "type": "number" })
}

fn object(props: &[(&str, Value)]) -> Value {
    let map: serde_json::Map<String, Value> = props
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    json!({ "type": "object", "properties": map })
}

fn time_schema() -> Value {
    object(&[
        ("sec", json!({"type": "integer"})),
        ("nsec", json!({"type": "integer"})),
    ])
}

fn vector3() -> Value {
    object(&[("x", number()), ("y", number()), ("z", number())])
}

fn quaternion_schema() -> Value {
    object(&[
        ("x", number()),
        ("y", number()),
        ("z", number()),
        ("w", number()),
    ])
}

fn pose_schema() -> Value {
    object(&[
        ("position", vector3()),
        ("orientation", quaternion_schema()),
    ])
}

fn string() -> Value {
    json!({ "type": "string" })
}

fn array(items: Value) -> Value {
    json!({ "type": "array", "items": items })
}

fn titled(title: &str, mut v: Value) -> Value {
    v["title"] = title.into();
    v["$schema"] = "https://json-schema.org/draft/2020-12/schema".into();
    v
}

/// JSON Schema of `foxglove.PoseInFrame`.
pub fn pose_in_frame() -> Value {
    let props = [
        ("timestamp", time_schema()),
        ("frame_id", string()),
        ("pose", pose_schema()),
    ];
    titled("foxglove.PoseInFrame", object(&props))
}

/// JSON Schema of `foxglove.FrameTransforms`.
pub fn frame_transforms() -> Value {
    let tf = object(&[
        ("timestamp", time_schema()),
        ("parent_frame_id", string()),
        ("child_frame_id", string()),
        ("translation", vector3()),
        ("rotation", quaternion_schema()),
    ]);
    titled(
        "foxglove.FrameTransforms",
        object(&[("transforms", array(tf))]),
    )
}

/// JSON Schema of `foxglove.SceneUpdate` (the cube and line primitives written; the other
/// primitive lists are present and empty).
pub fn scene_update() -> Value {
    let color = object(&[
        ("r", number()),
        ("g", number()),
        ("b", number()),
        ("a", number()),
    ]);
    let cube = object(&[
        ("pose", pose_schema()),
        ("size", vector3()),
        ("color", color.clone()),
    ]);
    let line = object(&[
        ("type", json!({ "type": "integer" })),
        ("pose", pose_schema()),
        ("thickness", number()),
        ("scale_invariant", json!({ "type": "boolean" })),
        ("points", array(vector3())),
        ("color", color),
        ("colors", array(json!({ "type": "object" }))),
        ("indices", array(json!({ "type": "integer" }))),
    ]);
    let empty = || array(json!({ "type": "object" }));
    let entity = object(&[
        ("timestamp", time_schema()),
        ("frame_id", string()),
        ("id", string()),
        ("lifetime", time_schema()),
        ("frame_locked", json!({ "type": "boolean" })),
        ("metadata", empty()),
        ("arrows", empty()),
        ("cubes", array(cube)),
        ("spheres", empty()),
        ("cylinders", empty()),
        ("lines", array(line)),
        ("triangles", empty()),
        ("texts", empty()),
        ("models", empty()),
    ]);
    let deletion = object(&[
        ("timestamp", time_schema()),
        ("type", json!({"type": "integer"})),
        ("id", string()),
    ]);
    titled(
        "foxglove.SceneUpdate",
        object(&[("deletions", array(deletion)), ("entities", array(entity))]),
    )
}

/// JSON Schema of the `/margins` messages.
pub fn margins() -> Value {
    titled(
        "landing_sim.Margins",
        object(&[
            ("timestamp", time_schema()),
            ("safety_margin_m", number()),
            ("touchdown_margin_mps", number()),
            ("distance_m", number()),
            ("height_above_deck_m", number()),
            ("relative_vertical_velocity_mps", number()),
            ("violation", json!({ "type": "boolean" })),
            ("phase", json!({ "type": "integer" })),
        ]),
    )
}

/// JSON Schema of the `/solver` messages.
pub fn solver() -> Value {
    let int = || json!({ "type": "integer" });
    titled(
        "landing_sim.Solver",
        object(&[
            ("timestamp", time_schema()),
            ("horizontal_status", int()),
            ("horizontal_iterations", int()),
            ("horizontal_us", number()),
            ("vertical_status", int()),
            ("vertical_iterations", int()),
            ("vertical_us", number()),
            ("horizontal_fallback_steps", int()),
            ("vertical_fallback_steps", int()),
        ]),
    )
}
