//! Procedural test scenes, seeded and deterministic, generated at run time, each with
//! named walkthroughs. A scene name may also be a path to an OBJ file.

mod cathedral;
mod city;
mod office;
mod powerplant;
pub mod shapes;

use crate::error::{Error, Result};
use crate::walkthrough::CameraPath;
use glam::Vec3;
use std::path::Path;
use vislab_raster::{Animation, Material, Mesh, Motion, Object, Scene};

/// How big a generated scene is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scale {
    /// Seconds-long tests and CI.
    Tiny,
    /// The experiments' scale (the city has ≥ 1M triangles and ≥ 10,000 objects).
    Default,
    /// ≥ 5M triangles.
    Large,
}

impl Scale {
    pub const ALL: [Scale; 3] = [Scale::Tiny, Scale::Default, Scale::Large];

    pub fn name(self) -> &'static str {
        match self {
            Scale::Tiny => "tiny",
            Scale::Default => "default",
            Scale::Large => "large",
        }
    }

    pub fn parse(s: &str) -> Result<Scale> {
        Scale::ALL
            .into_iter()
            .find(|x| x.name() == s)
            .ok_or_else(|| Error::new(format!("--scale {s}"), "unknown scale (expected tiny, default or large)"))
    }

    /// Picks one of three values by scale.
    pub(crate) fn pick<T>(self, tiny: T, default: T, large: T) -> T {
        match self {
            Scale::Tiny => tiny,
            Scale::Default => default,
            Scale::Large => large,
        }
    }
}

/// The procedural scenes, with a line on each.
pub const SCENES: [(&str, &str); 4] = [
    ("city", "Vienna-like 2.5D city: streets, facades, trees; hidden at street level, open above the roofs"),
    ("powerplant", "3D industrial interior: boilers, pipe runs, catwalks, stairs; high depth complexity"),
    ("office", "multi-storey office: rooms, corridors, doors, windows, stairwells (indoor view cells)"),
    ("cathedral", "Sibenik-like nave: columns, arches, vaults, pews, and three animated objects (AO)"),
];

/// A scene with its walkthroughs.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub scene: Scene,
    pub scale: Scale,
    pub seed: u64,
    /// Named paths, `scene/name`; `auto/orbit` and `auto/fly` are always present.
    pub paths: Vec<CameraPath>,
}

impl LoadedScene {
    /// Looks a walkthrough up by name; `street` and `city/street` both name `city/street`,
    /// and a path to a file loads a user path.
    pub fn path(&self, name: &str) -> Result<CameraPath> {
        if let Some(p) = self.paths.iter().find(|p| p.name == name || p.name.rsplit('/').next() == Some(name)) {
            return Ok(p.clone());
        }
        let file = Path::new(name);
        if file.is_file() {
            let text = std::fs::read_to_string(file).map_err(|e| Error::io(file, e))?;
            return CameraPath::parse(&text, name);
        }
        let known: Vec<&str> = self.paths.iter().map(|p| p.name.as_str()).collect();
        Err(Error::new(
            format!("--path {name}"),
            format!("unknown path for scene {} (known: {}; or a path file)", self.scene.name, known.join(", ")),
        ))
    }
}

/// Generates a procedural scene by name, or loads an OBJ file when `name` is a path.
pub fn load(name: &str, scale: Scale, seed: u64) -> Result<LoadedScene> {
    let (scene, mut paths) = match name {
        "city" => city::generate(scale, seed),
        "powerplant" => powerplant::generate(scale, seed),
        "office" => office::generate(scale, seed),
        "cathedral" => cathedral::generate(scale, seed),
        _ if name.ends_with(".obj") || Path::new(name).exists() => (crate::obj::load(Path::new(name))?, vec![]),
        _ => {
            let known: Vec<&str> = SCENES.iter().map(|s| s.0).collect();
            return Err(Error::new(
                format!("--scene {name}"),
                format!("unknown scene (known: {}; or an .obj file)", known.join(", ")),
            ));
        }
    };
    let frames = scale.pick(48, 600, 600);
    let bounds = scene.bounds(0);
    paths.push(CameraPath::orbit(&bounds, frames));
    paths.push(CameraPath::fly(&bounds, frames));
    Ok(LoadedScene { scene, scale, seed, paths })
}

/// Rotates a scene by `degrees` about the vertical axis through the centre of its
/// bounds: every mesh and every walkthrough (the rotated office of thesis fig. 3.11,
/// where axis-aligned planes no longer follow the walls). Animations keep their
/// world-space motion.
pub fn rotate(s: &mut LoadedScene, degrees: f32) {
    if degrees == 0.0 {
        return;
    }
    let b = s.scene.bounds(0);
    let c = Vec3::new(0.5 * (b.min.x + b.max.x), 0.0, 0.5 * (b.min.z + b.max.z));
    let r = glam::Mat4::from_translation(c)
        * glam::Mat4::from_rotation_y(degrees.to_radians())
        * glam::Mat4::from_translation(-c);
    for o in &mut s.scene.objects {
        for p in &mut o.mesh.positions {
            *p = r.transform_point3(*p);
        }
        o.local_bounds = o.mesh.bounds();
    }
    for path in &mut s.paths {
        for k in &mut path.keys {
            (k.eye, k.target) = (r.transform_point3(k.eye), r.transform_point3(k.target));
        }
    }
}

/// Collects objects and materials while a generator runs.
pub(crate) struct SceneBuilder {
    scene: Scene,
}

impl SceneBuilder {
    pub fn new(name: &str) -> Self {
        SceneBuilder { scene: Scene { name: name.into(), objects: vec![], materials: vec![] } }
    }

    /// Adds a material; `shader_cost` 1 is the reference shader.
    pub fn material(&mut self, name: &str, albedo: [f32; 3], shader_cost: f32) -> u32 {
        self.scene.materials.push(Material { name: name.into(), albedo: Vec3::from(albedo), shader_cost });
        self.scene.materials.len() as u32 - 1
    }

    pub fn add(&mut self, name: String, mesh: Mesh, material: u32) {
        if !mesh.triangles.is_empty() {
            self.scene.objects.push(Object::new(name, mesh, material, Motion::Static));
        }
    }

    pub fn add_dynamic(&mut self, name: String, mesh: Mesh, material: u32, animation: Animation) {
        self.scene.objects.push(Object::new(name, mesh, material, Motion::Dynamic(animation)));
    }

    pub fn finish(self) -> Scene {
        self.scene
    }
}

/// A path with the generators' defaults.
pub(crate) fn path(name: &str, frames: u32, far: f32, keys: &[([f32; 3], [f32; 3])]) -> CameraPath {
    use crate::walkthrough::Key;
    CameraPath {
        name: name.into(),
        frames,
        fov_deg: 60.0,
        near: 0.1,
        far,
        keys: keys.iter().map(|(e, t)| Key { eye: Vec3::from(*e), target: Vec3::from(*t) }).collect(),
    }
}
