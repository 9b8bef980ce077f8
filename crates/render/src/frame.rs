//! An orthonormal frame around a unit vector, for moving directions between world and local space.

use glam::Vec3;

/// Three orthonormal axes; `normal` is the local +z axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Local +x in world space.
    pub tangent: Vec3,
    /// Local +y in world space.
    pub bitangent: Vec3,
    /// Local +z in world space.
    pub normal: Vec3,
}

impl Frame {
    /// A frame whose +z is the unit vector `normal`, built without branches on its direction
    /// (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
    #[must_use]
    pub fn from_normal(normal: Vec3) -> Self {
        let sign = 1.0f32.copysign(normal.z);
        let a = -1.0 / (sign + normal.z);
        let b = normal.x * normal.y * a;
        let tangent = Vec3::new(1.0 + sign * normal.x * normal.x * a, sign * b, -sign * normal.x);
        let bitangent = Vec3::new(b, sign + normal.y * normal.y * a, -normal.y);
        Self { tangent, bitangent, normal }
    }

    /// A local direction expressed in world space.
    #[inline]
    #[must_use]
    pub fn world_from_local(&self, local: Vec3) -> Vec3 {
        self.tangent * local.x + self.bitangent * local.y + self.normal * local.z
    }

    /// A world direction expressed in this frame.
    #[inline]
    #[must_use]
    pub fn local_from_world(&self, world: Vec3) -> Vec3 {
        Vec3::new(world.dot(self.tangent), world.dot(self.bitangent), world.dot(self.normal))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_orthonormal_for_every_octant_and_the_poles() {
        let normals = [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.4, -0.866).normalize(),
            Vec3::new(-1e-8, 1e-8, -1.0).normalize(),
        ];
        for normal in normals {
            let frame = Frame::from_normal(normal);
            for (axis, other) in
                [(frame.tangent, frame.bitangent), (frame.bitangent, frame.normal), (frame.tangent, frame.normal)]
            {
                assert!(axis.dot(other).abs() < 1e-6);
                assert!((axis.length() - 1.0).abs() < 1e-6);
            }
            assert!(frame.tangent.cross(frame.bitangent).dot(frame.normal) > 0.999, "right-handed");
            let direction = Vec3::new(0.2, 0.5, 0.7).normalize();
            let round_trip = frame.local_from_world(frame.world_from_local(direction));
            assert!((round_trip - direction).length() < 1e-6);
        }
    }
}
