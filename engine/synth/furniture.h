#pragma once
// Procedural furniture: rigid templates built from closed primitive parts (boxes, cylinders, slabs).
//
// Object frame of every template: origin at the floor (y = 0 is the bottom of the object) below the
// centre of its footprint, +Y up, the front (seat, doors, open side, the user's side of a desk) facing
// +Z and the back facing -Z, so a template placed "against a wall" has its -Z side towards the wall.
// Every part is a closed, outward-wound triangle mesh; parts of one template may touch or overlap.
// Vertex colours hold the material colour of each part (the scanner reads them per hit triangle).
#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/mesh.h"
#include "engine/core/random.h"

namespace rescan::synth {

// Furniture kinds. Classes are NYU40 ids (engine/core/class_table.h).
enum class Kind {
  kChairFourLeg,    // chair (5): four square legs, slatted back
  kChairSpindle,    // chair (5): round legs, spindle back
  kChairOffice,     // chair (5): five-star base, column, seat, back
  kTable,           // table (7): dining table, four legs
  kCoffeeTable,     // table (7): low table, panel or leg base
  kDesk,            // desk (14): top, side panel, drawer pedestal
  kSofa,            // sofa (6): base, cushions, back, arms
  kBed,             // bed (4): divan base to the floor, mattress, headboard, pillow
  kNightStand,      // night_stand (32): drawer box
  kTableLamp,       // lamp (35): base, stem, shade (rests on a night stand or desk)
  kFloorLamp,       // lamp (35): heavy base, pole, shade
  kBox,             // box (29): cardboard box
  kBooks,           // books (23): a small stack (rests on a desk or table)
  kOtherFurniture,  // otherfurniture (39): ottoman, stool or bin
  kCabinet,         // cabinet (3, static): doors and handles
  kBookshelf,       // bookshelf (10, static): open shelves with books
  kCounter,         // counter (12, static): base cabinets and an overhanging top
  kDoor,            // door (8, static): slab, frame and handle, on a wall
  kWindow,          // window (9, static): frame, pane and sill, on a wall
  kPicture,         // picture (11, static): framed picture, on a wall
  // Small props and fixed fittings of real rooms (the cluttered presets; docs/truth_format.md):
  kBottle,          // otherprop (40): bottle with a neck (rests on a support)
  kCup,             // otherprop (40): mug (rests on a support)
  kMonitor,         // otherprop (40): screen on a foot (rests on a desk)
  kKeyboard,        // otherprop (40): flat slab (rests on a desk)
  kPillow,          // pillow (18): soft slab (rests on a bed or sofa)
  kBag,             // bag (37): bag with a handle, on the floor or a support
  kTowel,           // towel (27): folded stack
  kClothes,         // clothes (21): a loose pile
  kPlant,           // otherprop (40): pot and foliage
  kBin,             // otherfurniture (39): waste bin
  kTelevision,      // television (25, static): flat screen on a wall
  kWhiteboard,      // whiteboard (30, static): board with a tray, on a wall
  kSink,            // sink (34, static): vanity with a basin, against a wall
  kToilet,          // toilet (33, static): pedestal, bowl, tank
  kBathtub,         // bathtub (36, static): tub with a recessed basin, against a wall
  kRefrigerator,    // refrigerator (24, static): tall box with doors
  kShelves,         // shelves (15, static): open boards on posts; props rest on every board
  kClutter,         // unannotated (class 0, no instance): loose things nobody labelled
  kWallBlock,       // wall (1, static): a solid block in a corner that makes the room L-shaped
};

// One rigid model, shared by every identical copy in a scene.
struct Template {
  std::string name;            // unique within a scene, e.g. "chair.spindle.0"
  Kind kind = Kind::kBox;
  std::int32_t class_id = 0;   // NYU40
  bool is_static = false;      // structure: never moves (walls, floor, cabinet, bookshelf, ...)
  TriangleMesh mesh;           // object frame (see above); vertex colours set
  Aabb bounds;                 // of mesh, object frame; the footprint is bounds' x-z rectangle
  float support_height = -1.f; // top surface others may rest on (table top...), metres; < 0: none
  Eigen::Vector2f support_half = Eigen::Vector2f::Zero();  // usable half-size (x, z) of that top ...
  Eigen::Vector2f support_center = Eigen::Vector2f::Zero();  // ... around this (x, z), object frame
  std::vector<float> shelf_levels;  // lower boards others may rest on (shelves), metres, below support_height
  float shelf_clearance = 0.f;      // free height above each lower board, metres
};

// Whether a kind is a small prop that rests on a support surface (desk, table, shelf, bed, sofa, ...).
bool isPropKind(Kind kind);

// Class of a kind (NYU40 id) and whether it is static structure.
std::int32_t classOf(Kind kind);
bool isStaticKind(Kind kind);
const char* kindName(Kind kind);  // "chair.spindle", "table", ... (the template name prefix)

// A new template of `kind` with dimensions and materials drawn from `rng` (deterministic for its state).
// `name` becomes Template::name.
Template makeTemplate(Kind kind, Rng& rng, const std::string& name);

// Structure templates: a wall slab of interior length `length`, height `height`, thickness `thickness`
// (object frame: x in [-length/2, length/2], y in [0, height], z in [-thickness, 0], so +Z faces the room),
// and a floor slab covering [-hx, hx] x [-hz, hz] with its top at y = 0.
Template makeWall(float length, float height, float thickness, Rgb color, const std::string& name);
Template makeFloor(float half_x, float half_z, float thickness, Rgb color, const std::string& name);
// A solid block of wall covering [-half_x, half_x] x [-half_z, half_z] from the floor to `height`
// (kind kWallBlock, class wall): cut into a corner it makes the room L-shaped.
Template makeWallBlock(float half_x, float half_z, float height, Rgb color, const std::string& name);

// Mesh primitives (closed, outward winding, every vertex coloured `color`), appended to `mesh`.
void appendBox(TriangleMesh& mesh, const Vec3f& min, const Vec3f& max, Rgb color);
// A box of half-size `half` centred at `center`, turned by `yaw` radians about +Y (Pose::floor convention).
void appendYawedBox(TriangleMesh& mesh, const Vec3f& center, const Vec3f& half, float yaw, Rgb color);
// A vertical cylinder (axis +Y) from `base` (centre of the bottom cap) up by `height`, `segments` >= 3.
void appendCylinder(TriangleMesh& mesh, const Vec3f& base, float radius, float height, int segments, Rgb color);
// `src` mapped by `pose`, appended to `mesh`; vertex attributes copied (all-or-nothing per attribute).
void appendTransformed(TriangleMesh& mesh, const TriangleMesh& src, const Pose& pose);

}  // namespace rescan::synth
