// ShapeScene: an Embree scene of one textured shape — a plane, a cylinder or a box — seen by
// a pinhole camera and lit by a point or directional light. Tracing a frame gives, per pixel,
// the texture coordinates (in tiles) and the local view and light directions in the
// surface's tangent frame, which a texture model (e.g. a TensorTexture) turns into radiance.
// Geometry is tessellated into quads for Embree; texture coordinates and frames come from the
// exact parameterisation of the shape at the hit point, not from the facets.
#pragma once

#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "simulator/scene.h"

namespace btf {

enum class ShapeKind { Plane, Cylinder, Box };

/// "plane", "cylinder" or "box"; throws InputError naming `option` for anything else.
ShapeKind parse_shape_kind(const std::string& name, const std::string& option);
const char* shape_kind_name(ShapeKind kind);

/// A shape centred on the origin, its axis along world +z. Lengths in world units.
struct Shape {
    ShapeKind kind = ShapeKind::Plane;
    /// Plane: edge of the square in z = 0. Cylinder: height. Box: edge of the cube.
    double size = 2.0;
    /// Cylinder radius.
    double radius = 0.5;
    /// Cylinder: closed by two disks.
    bool capped = true;
    /// Texture tiles per world unit of length (the texture repeats, wrapping).
    double tiles_per_unit = 1.0;
    /// Cylinder: facets around the axis (frames and uv stay exact; only the silhouette is
    /// polygonal).
    int segments = 512;
};

/// Checks the shape's numbers; throws InputError naming the field.
void validate(const Shape& shape);

/// Faces of a shape: each has its own texture chart and tangent frame.
enum class Face : uint8_t { Plane, Side, CapTop, CapBottom, PosX, NegX, PosY, NegY, PosZ, NegZ };
inline constexpr int kFaceCount = int(Face::NegZ) + 1;

/// An orthonormal right-handed frame: tangent = ∂P/∂u direction, bitangent = ∂P/∂v direction,
/// normal = tangent × bitangent (outward). Local x, y, z of the texture (sample) frame.
struct TangentFrame {
    Eigen::Vector3f tangent, bitangent, normal;
    /// World direction → components in the frame (the texture's sample frame).
    Eigen::Vector3f to_local(const Eigen::Vector3f& w) const {
        return {tangent.dot(w), bitangent.dot(w), normal.dot(w)};
    }
};

/// The parameterisation at a point: texture coordinates in tiles (u along the tangent, v
/// along the bitangent; the integer part is the tile) and the frame.
struct SurfacePoint {
    Eigen::Vector2f uv;
    TangentFrame frame;
};

/// Texture coordinates and frame of `shape` at point p on (or, for a facet, near) `face`.
/// Pure: the cylinder side uses p's azimuth about the axis, the flat faces p's coordinates.
SurfacePoint surface_point(const Shape& shape, Face face, const Eigen::Vector3f& p);

/// Half the edges of the shape's axis-aligned bounding box (centred on the origin).
Eigen::Vector3f half_extent(const Shape& shape);

/// Texture tiles around the cylinder: a whole number so the texture wraps seamlessly.
int cylinder_tiles_around(const Shape& shape);

/// A pinhole perspective camera.
struct PinholeCamera {
    Eigen::Vector3f eye{0, -3, 3}, target{0, 0, 0}, up{0, 0, 1};
    double vfov_deg = 40;
    int width = 640, height = 480;

    /// Unit direction of the ray through image point (px, py) in pixels (row 0 at the top;
    /// pixel centres at +0.5).
    Eigen::Vector3f ray_direction(double px, double py) const;
};

/// Checks the camera; throws InputError naming the field.
void validate(const PinholeCamera& camera);

/// A directional light (from `direction`, giving `intensity` irradiance on a surface facing
/// it) or a point light at `position` (irradiance intensity / distance² facing it).
struct SceneLight {
    bool directional = true;
    Eigen::Vector3f direction{0, 0, 1};  ///< unit, towards the light
    Eigen::Vector3f position{0, 0, 3};
    float intensity = 1;
};

/// What one camera ray sees.
struct ShapeHit {
    Eigen::Vector3f position;
    float distance = 0;
    Face face = Face::Plane;
    SurfacePoint point;
};

/// A pixel of a traced frame, ready for a texture model.
struct TracedPixel {
    bool hit = false;
    Face face = Face::Plane;
    float u = 0, v = 0;              ///< texture coordinates in tiles
    Eigen::Vector3f view{0, 0, 1};   ///< local (tangent-frame) direction towards the camera
    Eigen::Vector3f light{0, 0, 1};  ///< local direction towards the light
    float irradiance = 0;            ///< light arriving (facing it), 0 when shadowed
};

struct TraceOptions {
    /// A shadow ray per hit that faces the light (only non-convex shapes — the open
    /// cylinder — can shadow themselves).
    bool shadows = false;
    /// Primary rays as packets of 8 (rtcIntersect8) rather than one by one.
    bool packets = true;
};

class ShapeScene {
  public:
    /// Builds the Embree scene; throws InputError for a bad shape.
    explicit ShapeScene(const Shape& shape);
    ~ShapeScene();
    ShapeScene(const ShapeScene&) = delete;
    ShapeScene& operator=(const ShapeScene&) = delete;

    const Shape& shape() const { return shape_; }
    /// Radius of a sphere about the origin holding the shape.
    double bounding_radius() const;

    /// First hit along origin + t·direction (direction unit), t > 0.
    std::optional<ShapeHit> intersect(const Eigen::Vector3f& origin,
                                      const Eigen::Vector3f& direction) const;
    /// Whether anything blocks origin + t·direction for t in (0, tfar).
    bool occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction,
                  float tfar) const;

    /// Traces rows [y0, y1) of the camera's image into out (width × (y1 − y0) pixels,
    /// row-major). Thread-safe: call for disjoint rows from several threads.
    void trace_rows(const PinholeCamera& camera, const SceneLight& light, int y0, int y1,
                    TracedPixel* out, const TraceOptions& options = {}) const;

    /// The shading inputs at a hit seen from `eye`.
    TracedPixel shade_inputs(const ShapeHit& hit, const Eigen::Vector3f& eye,
                             const SceneLight& light, const TraceOptions& options) const;

  private:
    void build_mesh();

    Shape shape_;
    EmbreeDevice device_;
    RTCScene scene_ = nullptr;
    std::vector<float> vertices_;  // x y z per vertex, plus one float of padding
    std::vector<uint32_t> quads_;
    std::vector<Face> face_of_quad_;
};

}  // namespace btf
