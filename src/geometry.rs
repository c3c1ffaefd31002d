//! Primitive shapes shared by obstacles, the grasped object and robot links, and their
//! conversion to parry3d shapes. Conventions follow the scene format: a box is given by its
//! full size, a cylinder's axis is local z (the object's cylinder is rotated so its axis is
//! local x), a capsule's cylindrical part has `length` along local z.

use parry3d::shape::SharedShape;

#[derive(Clone, Debug, PartialEq)]
pub enum Primitive {
    /// Full edge lengths along local x, y, z.
    Box {
        size: [f64; 3],
    },
    /// Axis = local z, centred at the origin.
    Cylinder {
        radius: f64,
        length: f64,
    },
    Sphere {
        radius: f64,
    },
    /// Cylindrical part of `length` along local z plus two hemispherical caps.
    Capsule {
        radius: f64,
        length: f64,
    },
    /// Convex hull of a mesh's vertices (URDF meshes, STL/OBJ).
    ConvexHull {
        points: Vec<[f64; 3]>,
    },
}

impl Primitive {
    /// The parry3d shape and the pose of parry's shape frame in the primitive's frame
    /// (identity except for cylinders, whose axis parry puts on y). `None` for a mesh whose
    /// points have no hull (all coplanar).
    pub fn to_shape(&self) -> Option<(parry3d::math::Pose, SharedShape)> {
        let id = parry3d::math::Pose::IDENTITY;
        Some(match self {
            Primitive::Box { size } => (
                id,
                SharedShape::cuboid(
                    (size[0] * 0.5) as f32,
                    (size[1] * 0.5) as f32,
                    (size[2] * 0.5) as f32,
                ),
            ),
            Primitive::Cylinder { radius, length } => {
                // parry's cylinder axis is y; ours is z: rotate y onto z.
                let cyl = SharedShape::cylinder((length * 0.5) as f32, *radius as f32);
                let rot = glam::Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
                (parry3d::math::Pose::from_parts(glam::Vec3::ZERO, rot), cyl)
            }
            Primitive::Sphere { radius } => (id, SharedShape::ball(*radius as f32)),
            Primitive::Capsule { radius, length } => (
                id,
                SharedShape::capsule(
                    glam::Vec3::new(0.0, 0.0, -(length * 0.5) as f32),
                    glam::Vec3::new(0.0, 0.0, (length * 0.5) as f32),
                    *radius as f32,
                ),
            ),
            Primitive::ConvexHull { points } => {
                let pts: Vec<glam::Vec3> = points
                    .iter()
                    .map(|p| glam::Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32))
                    .collect();
                (id, SharedShape::convex_hull(&pts)?)
            }
        })
    }

    /// The parry shape placed at `pose` (the primitive's frame in some parent frame): the
    /// parry pose to use with it, which includes the cylinder axis turn of [`Primitive::to_shape`].
    pub fn placed_shape(
        &self,
        pose: &crate::math::Pose,
    ) -> Option<(parry3d::math::Pose, SharedShape)> {
        let (inner, shape) = self.to_shape()?;
        Some((crate::math::to_parry(pose) * inner, shape))
    }

    /// Radius of a ball around the frame origin that contains the shape; used by the
    /// certified motion check to bound how far a point of the shape can travel.
    pub fn bounding_radius(&self) -> f64 {
        match self {
            Primitive::Box { size } => {
                0.5 * (size[0] * size[0] + size[1] * size[1] + size[2] * size[2]).sqrt()
            }
            Primitive::Cylinder { radius, length } => {
                (radius * radius + 0.25 * length * length).sqrt()
            }
            Primitive::Sphere { radius } => *radius,
            Primitive::Capsule { radius, length } => radius + 0.5 * length,
            Primitive::ConvexHull { points } => points
                .iter()
                .map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt())
                .fold(0.0, f64::max),
        }
    }

    pub fn kind(&self) -> &'static str {
        match self {
            Primitive::Box { .. } => "box",
            Primitive::Cylinder { .. } => "cylinder",
            Primitive::Sphere { .. } => "sphere",
            Primitive::Capsule { .. } => "capsule",
            Primitive::ConvexHull { .. } => "convex_hull",
        }
    }
}
