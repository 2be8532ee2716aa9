// Furniture templates from primitive parts. Dimensions are typical catalogue ranges (metres).
#include "engine/synth/furniture.h"

#include <algorithm>
#include <cmath>

#include "engine/core/error.h"

namespace rescan::synth {
namespace {

constexpr float kPi = 3.14159265358979f;

// Outward-wound box faces over the corner numbering i = x | y << 1 | z << 2.
constexpr std::uint32_t kBoxFaces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                            {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};

void appendCorners(TriangleMesh& mesh, const Vec3f (&corners)[8], Rgb color) {
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  for (const auto& c : corners) {
    mesh.vertices.positions.push_back(c);
    mesh.vertices.colors.push_back(color);
  }
  for (const auto& f : kBoxFaces) mesh.faces.push_back({base + f[0], base + f[1], base + f[2]});
}

std::uint8_t clampByte(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0l, 255l)); }

// A palette colour with a small random shift, so identical kinds differ between templates.
Rgb pick(Rng& rng, std::initializer_list<Rgb> palette, double jitter = 10.0) {
  const Rgb base = *(palette.begin() + rng.index(palette.size()));
  const double s = rng.uniform(-jitter, jitter);
  return {clampByte(base[0] + s), clampByte(base[1] + s), clampByte(base[2] + s)};
}
Rgb wood(Rng& rng) { return pick(rng, {{139, 94, 60}, {160, 120, 80}, {101, 67, 33}, {196, 164, 132}, {120, 80, 50}, {210, 190, 160}}); }
Rgb fabric(Rng& rng) {
  return pick(rng, {{70, 90, 140}, {150, 60, 60}, {90, 120, 90}, {120, 120, 125}, {200, 190, 170}, {60, 60, 60}, {170, 130, 90}});
}
Rgb metal(Rng& rng) { return pick(rng, {{170, 170, 175}, {60, 60, 65}, {200, 200, 205}, {40, 40, 40}}, 5.0); }
Rgb paint(Rng& rng) { return pick(rng, {{235, 235, 230}, {220, 215, 205}, {200, 205, 210}, {90, 95, 100}}, 6.0); }
Rgb darker(Rgb c, double f = 0.75) { return {clampByte(c[0] * f), clampByte(c[1] * f), clampByte(c[2] * f)}; }

float u(Rng& rng, float lo, float hi) { return static_cast<float>(rng.uniform(lo, hi)); }

// Four square legs of side `s` inset by `inset` from the rectangle [-hx, hx] x [-hz, hz], height h.
void legs(TriangleMesh& m, float hx, float hz, float inset, float s, float h, Rgb c) {
  for (int i = 0; i < 4; ++i) {
    const float x = (i & 1) ? hx - inset - s : -hx + inset;
    const float z = (i & 2) ? hz - inset - s : -hz + inset;
    appendBox(m, {x, 0.f, z}, {x + s, h, z + s}, c);
  }
}

void roundLegs(TriangleMesh& m, float hx, float hz, float inset, float r, float h, Rgb c) {
  for (int i = 0; i < 4; ++i) {
    const float x = (i & 1) ? hx - inset - r : -hx + inset + r;
    const float z = (i & 2) ? hz - inset - r : -hz + inset + r;
    appendCylinder(m, {x, 0.f, z}, r, h, 10, c);
  }
}

void chairFourLeg(Template& t, Rng& rng) {
  const float hx = u(rng, 0.21f, 0.25f), hz = u(rng, 0.21f, 0.25f), seat = u(rng, 0.43f, 0.47f);
  const float back = u(rng, 0.80f, 0.95f), s = u(rng, 0.035f, 0.045f);
  const Rgb frame = wood(rng), cushion = rng.uniform() < 0.5 ? fabric(rng) : frame;
  legs(t.mesh, hx, hz, 0.f, s, seat - 0.04f, frame);
  appendBox(t.mesh, {-hx, seat - 0.04f, -hz}, {hx, seat, hz}, cushion);
  // back posts continue the rear legs; two horizontal slats between them
  appendBox(t.mesh, {-hx, seat, -hz}, {-hx + s, back, -hz + s}, frame);
  appendBox(t.mesh, {hx - s, seat, -hz}, {hx, back, -hz + s}, frame);
  const int slats = 2 + static_cast<int>(rng.index(2));
  for (int i = 0; i < slats; ++i) {
    const float y1 = back - 0.02f - i * 0.12f;
    appendBox(t.mesh, {-hx + s, y1 - 0.07f, -hz + 0.005f}, {hx - s, y1, -hz + 0.025f}, frame);
  }
  t.support_height = -1.f;
}

void chairSpindle(Template& t, Rng& rng) {
  const float hx = u(rng, 0.21f, 0.24f), hz = u(rng, 0.21f, 0.24f), seat = u(rng, 0.44f, 0.47f);
  const float back = u(rng, 0.85f, 1.0f), r = u(rng, 0.015f, 0.02f);
  const Rgb c = wood(rng);
  roundLegs(t.mesh, hx, hz, 0.01f, r, seat - 0.035f, c);
  appendBox(t.mesh, {-hx, seat - 0.035f, -hz}, {hx, seat, hz}, c);
  const int spindles = 4 + static_cast<int>(rng.index(3));
  const float rail_y = back - 0.06f;
  for (int i = 0; i < spindles + 2; ++i) {  // two posts plus the spindles between them
    const float x = -hx + r + (2 * hx - 2 * r) * i / static_cast<float>(spindles + 1);
    const float rr = (i == 0 || i == spindles + 1) ? r : 0.6f * r;
    appendCylinder(t.mesh, {x, seat, -hz + r + 0.005f}, rr, rail_y - seat + 0.01f, 8, c);
  }
  appendBox(t.mesh, {-hx, rail_y, -hz}, {hx, back, -hz + 0.035f}, c);
}

void chairOffice(Template& t, Rng& rng) {
  const float leg = u(rng, 0.28f, 0.33f), seat = u(rng, 0.45f, 0.52f), back = u(rng, 0.9f, 1.15f);
  const float hs = u(rng, 0.23f, 0.26f);
  const Rgb base = metal(rng), cover = fabric(rng);
  const float yaw0 = u(rng, 0.f, 2 * kPi / 5);
  for (int i = 0; i < 5; ++i) {  // five-star base with casters
    const float a = yaw0 + 2 * kPi * i / 5;
    // Pose::floor yaw a maps +X to (cos a, 0, -sin a)
    const Vec3f dir(std::cos(a), 0.f, -std::sin(a));
    appendYawedBox(t.mesh, Vec3f(0.f, 0.075f, 0.f) + dir * (leg / 2), {leg / 2, 0.02f, 0.025f}, a, base);
    appendCylinder(t.mesh, dir * (leg - 0.02f), 0.025f, 0.055f, 8, darker(base, 0.5));
  }
  appendCylinder(t.mesh, {0.f, 0.05f, 0.f}, 0.05f, 0.06f, 12, base);
  appendCylinder(t.mesh, {0.f, 0.1f, 0.f}, 0.025f, seat - 0.18f, 10, base);
  appendBox(t.mesh, {-0.12f, seat - 0.1f, -0.12f}, {0.12f, seat - 0.07f, 0.12f}, base);  // tilt mechanism
  appendBox(t.mesh, {-hs, seat - 0.07f, -hs}, {hs, seat, hs}, cover);
  appendBox(t.mesh, {-0.03f, seat - 0.08f, -hs - 0.05f}, {0.03f, seat + 0.12f, -hs + 0.02f}, base);  // back bar
  appendBox(t.mesh, {-hs + 0.02f, seat + 0.1f, -hs - 0.07f}, {hs - 0.02f, back, -hs - 0.01f}, cover);
  if (rng.uniform() < 0.6) {  // armrests
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      const float x = sgn * (hs + 0.02f);
      appendBox(t.mesh, {x - 0.015f, seat - 0.07f, -0.05f}, {x + 0.015f, seat + 0.17f, 0.f}, base);
      appendBox(t.mesh, {x - 0.035f, seat + 0.17f, -0.15f}, {x + 0.035f, seat + 0.2f, 0.1f}, base);
    }
  }
}

void diningTable(Template& t, Rng& rng) {
  const float hx = u(rng, 0.6f, 0.9f), hz = u(rng, 0.38f, 0.5f), h = u(rng, 0.72f, 0.76f);
  const float th = u(rng, 0.03f, 0.045f), s = u(rng, 0.05f, 0.07f);
  const Rgb c = wood(rng);
  appendBox(t.mesh, {-hx, h - th, -hz}, {hx, h, hz}, c);
  legs(t.mesh, hx, hz, 0.05f, s, h - th, c);
  if (rng.uniform() < 0.6) {  // aprons under the top
    appendBox(t.mesh, {-hx + 0.05f + s, h - th - 0.08f, -hz + 0.06f}, {hx - 0.05f - s, h - th, -hz + 0.08f}, darker(c, 0.9));
    appendBox(t.mesh, {-hx + 0.05f + s, h - th - 0.08f, hz - 0.08f}, {hx - 0.05f - s, h - th, hz - 0.06f}, darker(c, 0.9));
  }
  t.support_height = h;
  t.support_half = {hx - 0.1f, hz - 0.1f};
}

void coffeeTable(Template& t, Rng& rng) {
  const float hx = u(rng, 0.42f, 0.6f), hz = u(rng, 0.25f, 0.32f), h = u(rng, 0.38f, 0.45f), th = 0.04f;
  const Rgb c = rng.uniform() < 0.7 ? wood(rng) : paint(rng);
  appendBox(t.mesh, {-hx, h - th, -hz}, {hx, h, hz}, c);
  if (rng.uniform() < 0.5) {
    legs(t.mesh, hx, hz, 0.03f, 0.045f, h - th, darker(c));
  } else {  // two panel ends and a lower shelf
    appendBox(t.mesh, {-hx, 0.f, -hz}, {-hx + 0.03f, h - th, hz}, c);
    appendBox(t.mesh, {hx - 0.03f, 0.f, -hz}, {hx, h - th, hz}, c);
    appendBox(t.mesh, {-hx + 0.03f, 0.08f, -hz + 0.02f}, {hx - 0.03f, 0.1f, hz - 0.02f}, darker(c, 0.9));
  }
  t.support_height = h;
  t.support_half = {hx - 0.08f, hz - 0.08f};
}

void desk(Template& t, Rng& rng) {
  const float hx = u(rng, 0.6f, 0.8f), hz = u(rng, 0.3f, 0.38f), h = u(rng, 0.73f, 0.76f), th = 0.03f;
  const Rgb c = rng.uniform() < 0.5 ? wood(rng) : paint(rng), front = darker(c, 0.85);
  appendBox(t.mesh, {-hx, h - th, -hz}, {hx, h, hz}, c);
  const float ped = u(rng, 0.38f, 0.45f);  // drawer pedestal width
  const bool left = rng.uniform() < 0.5;
  const float px0 = left ? -hx : hx - ped, px1 = left ? -hx + ped : hx;
  appendBox(t.mesh, {px0, 0.f, -hz + 0.02f}, {px1, h - th, hz - 0.02f}, c);
  for (int i = 0; i < 3; ++i) {  // drawer fronts with handles
    const float y0 = 0.03f + i * (h - th - 0.04f) / 3.f, y1 = y0 + (h - th - 0.04f) / 3.f - 0.01f;
    appendBox(t.mesh, {px0 + 0.01f, y0, hz - 0.02f}, {px1 - 0.01f, y1, hz}, front);
    appendBox(t.mesh, {0.5f * (px0 + px1) - 0.05f, y1 - 0.05f, hz}, {0.5f * (px0 + px1) + 0.05f, y1 - 0.035f, hz + 0.02f}, metal(rng));
  }
  const float sx0 = left ? hx - 0.03f : -hx, sx1 = left ? hx : -hx + 0.03f;  // side panel
  appendBox(t.mesh, {sx0, 0.f, -hz + 0.02f}, {sx1, h - th, hz - 0.02f}, c);
  appendBox(t.mesh, {std::min(px1, sx1) - 0.001f, 0.3f, -hz + 0.02f}, {std::max(px0, sx0) + 0.001f, h - th, -hz + 0.04f}, c);  // modesty panel
  t.support_height = h;
  t.support_half = {hx - 0.08f, hz - 0.08f};
}

void sofa(Template& t, Rng& rng) {
  const float hx = u(rng, 0.8f, 1.1f), hz = u(rng, 0.42f, 0.48f), seat = u(rng, 0.42f, 0.46f);
  const float back = u(rng, 0.78f, 0.9f), arm = u(rng, 0.14f, 0.2f), arm_h = u(rng, 0.58f, 0.66f);
  const Rgb c = fabric(rng), cushion = darker(c, 0.92);
  legs(t.mesh, hx, hz, 0.04f, 0.04f, 0.08f, {50, 40, 30});
  appendBox(t.mesh, {-hx, 0.08f, -hz}, {hx, 0.28f, hz}, c);  // base
  const int n = hx > 0.95f ? 3 : 2;
  const float w = (2 * (hx - arm)) / n;
  for (int i = 0; i < n; ++i)
    appendBox(t.mesh, {-hx + arm + i * w + 0.005f, 0.28f, -hz + 0.2f}, {-hx + arm + (i + 1) * w - 0.005f, seat, hz - 0.01f}, cushion);
  appendBox(t.mesh, {-hx + arm, 0.28f, -hz}, {hx - arm, back, -hz + 0.2f}, c);  // back
  appendBox(t.mesh, {-hx, 0.28f, -hz}, {-hx + arm, arm_h, hz}, c);
  appendBox(t.mesh, {hx - arm, 0.28f, -hz}, {hx, arm_h, hz}, c);
  // the seat cushions carry things (pillows, clothes, a bag)
  t.support_height = seat;
  t.support_half = {hx - arm - 0.03f, 0.5f * (2 * hz - 0.21f) - 0.03f};
  t.support_center = {0.f, 0.5f * (-hz + 0.2f + hz - 0.01f)};
}

void bed(Template& t, Rng& rng) {
  const bool dbl = rng.uniform() < 0.6;
  const float hx = dbl ? u(rng, 0.7f, 0.82f) : u(rng, 0.45f, 0.5f), hz = u(rng, 0.98f, 1.05f);
  const float base_h = u(rng, 0.28f, 0.34f), mat = u(rng, 0.18f, 0.24f), head = u(rng, 0.9f, 1.1f);
  const Rgb frame = rng.uniform() < 0.5 ? wood(rng) : fabric(rng);
  const Rgb sheet = pick(rng, {{235, 235, 240}, {200, 210, 225}, {220, 200, 190}, {180, 190, 170}});
  // divan base down to the floor: nothing under the bed is visible
  appendBox(t.mesh, {-hx, 0.f, -hz + 0.06f}, {hx, base_h, hz}, frame);
  appendBox(t.mesh, {-hx + 0.02f, base_h, -hz + 0.07f}, {hx - 0.02f, base_h + mat, hz - 0.01f}, sheet);
  appendBox(t.mesh, {-hx, 0.f, -hz}, {hx, head, -hz + 0.06f}, frame);  // headboard
  const int pillows = dbl ? 2 : 1;
  const float pw = (2 * hx - 0.1f) / pillows;
  for (int i = 0; i < pillows; ++i)
    appendBox(t.mesh, {-hx + 0.05f + i * pw + 0.02f, base_h + mat, -hz + 0.1f}, {-hx + 0.05f + (i + 1) * pw - 0.02f, base_h + mat + 0.12f, -hz + 0.45f},
              {245, 245, 245});
  // the mattress in front of the pillows carries things (a pillow, clothes, a bag)
  t.support_height = base_h + mat;
  t.support_half = {hx - 0.12f, 0.5f * (hz - 0.01f - (-hz + 0.5f)) - 0.02f};
  t.support_center = {0.f, 0.5f * (hz - 0.01f + (-hz + 0.5f))};
}

void nightStand(Template& t, Rng& rng) {
  const float hx = u(rng, 0.2f, 0.25f), hz = u(rng, 0.18f, 0.22f), h = u(rng, 0.48f, 0.6f);
  const Rgb c = rng.uniform() < 0.6 ? wood(rng) : paint(rng);
  appendBox(t.mesh, {-hx, 0.03f, -hz}, {hx, h, hz - 0.015f}, c);
  legs(t.mesh, hx, hz - 0.015f, 0.01f, 0.03f, 0.03f, darker(c));
  const int drawers = 1 + static_cast<int>(rng.index(2));
  for (int i = 0; i < drawers; ++i) {
    const float y1 = h - 0.03f - i * (h - 0.06f) / drawers, y0 = y1 - (h - 0.06f) / drawers + 0.015f;
    appendBox(t.mesh, {-hx + 0.02f, y0, hz - 0.015f}, {hx - 0.02f, y1, hz}, darker(c, 0.9));
    appendBox(t.mesh, {-0.03f, 0.5f * (y0 + y1) - 0.008f, hz}, {0.03f, 0.5f * (y0 + y1) + 0.008f, hz + 0.02f}, metal(rng));
  }
  t.support_height = h;
  t.support_half = {hx - 0.06f, hz - 0.06f};
}

void tableLamp(Template& t, Rng& rng) {
  const float stem = u(rng, 0.2f, 0.32f), shade_r = u(rng, 0.1f, 0.14f), shade_h = u(rng, 0.16f, 0.22f);
  const Rgb base = metal(rng), shade = pick(rng, {{240, 235, 220}, {230, 220, 200}, {200, 180, 150}, {250, 250, 250}});
  appendCylinder(t.mesh, {0.f, 0.f, 0.f}, u(rng, 0.06f, 0.08f), 0.025f, 16, base);
  appendCylinder(t.mesh, {0.f, 0.025f, 0.f}, 0.012f, stem, 8, base);
  appendCylinder(t.mesh, {0.f, 0.025f + stem - 0.05f, 0.f}, shade_r, shade_h, 20, shade);
}

void floorLamp(Template& t, Rng& rng) {
  const float pole = u(rng, 1.3f, 1.55f), shade_r = u(rng, 0.16f, 0.22f), shade_h = u(rng, 0.22f, 0.3f);
  const Rgb base = metal(rng), shade = pick(rng, {{240, 235, 220}, {230, 220, 200}, {250, 250, 250}});
  appendCylinder(t.mesh, {0.f, 0.f, 0.f}, u(rng, 0.13f, 0.16f), 0.03f, 20, base);
  appendCylinder(t.mesh, {0.f, 0.03f, 0.f}, 0.015f, pole, 8, base);
  appendCylinder(t.mesh, {0.f, 0.03f + pole - 0.08f, 0.f}, shade_r, shade_h, 24, shade);
}

void box(Template& t, Rng& rng, bool small) {
  const float hx = small ? u(rng, 0.1f, 0.18f) : u(rng, 0.18f, 0.32f), hz = small ? u(rng, 0.08f, 0.15f) : u(rng, 0.15f, 0.28f);
  const float h = small ? u(rng, 0.08f, 0.2f) : u(rng, 0.25f, 0.55f);
  const Rgb c = pick(rng, {{190, 150, 100}, {175, 135, 90}, {205, 170, 120}, {230, 230, 225}}, 8.0);
  appendBox(t.mesh, {-hx, 0.f, -hz}, {hx, h, hz}, c);
  appendBox(t.mesh, {-hx - 0.003f, h * 0.45f, -hz - 0.003f}, {hx + 0.003f, h * 0.55f, hz + 0.003f}, darker(c, 0.8));  // tape band
}

void books(Template& t, Rng& rng) {
  const int n = 2 + static_cast<int>(rng.index(3));
  float y = 0.f;
  for (int i = 0; i < n; ++i) {
    const float hx = u(rng, 0.09f, 0.14f), hz = u(rng, 0.07f, 0.1f), th = u(rng, 0.02f, 0.045f);
    const float dx = u(rng, -0.015f, 0.015f), dz = u(rng, -0.015f, 0.015f);
    appendBox(t.mesh, {dx - hx, y, dz - hz}, {dx + hx, y + th, dz + hz}, fabric(rng));
    y += th;
  }
}

void otherFurniture(Template& t, Rng& rng) {
  const int style = static_cast<int>(rng.index(3));
  if (style == 0) {  // ottoman
    const float hx = u(rng, 0.22f, 0.35f), hz = u(rng, 0.22f, 0.3f), h = u(rng, 0.38f, 0.45f);
    const Rgb c = fabric(rng);
    legs(t.mesh, hx, hz, 0.02f, 0.035f, 0.05f, {50, 40, 30});
    appendBox(t.mesh, {-hx, 0.05f, -hz}, {hx, h, hz}, c);
  } else if (style == 1) {  // stool: round seat on three legs
    const float r = u(rng, 0.15f, 0.19f), h = u(rng, 0.45f, 0.7f);
    const Rgb c = wood(rng);
    for (int i = 0; i < 3; ++i) {
      const float a = 2 * kPi * i / 3;
      appendCylinder(t.mesh, {0.7f * r * std::cos(a), 0.f, 0.7f * r * std::sin(a)}, 0.018f, h - 0.03f, 8, c);
    }
    appendCylinder(t.mesh, {0.f, h - 0.03f, 0.f}, r, 0.03f, 20, c);
  } else {  // bin
    appendCylinder(t.mesh, {0.f, 0.f, 0.f}, u(rng, 0.13f, 0.18f), u(rng, 0.3f, 0.45f), 20, pick(rng, {{60, 60, 60}, {200, 200, 200}, {60, 90, 140}}));
  }
}

void cabinet(Template& t, Rng& rng) {
  const float hx = u(rng, 0.4f, 0.6f), hz = u(rng, 0.22f, 0.3f), h = rng.uniform() < 0.5 ? u(rng, 0.8f, 1.0f) : u(rng, 1.7f, 2.0f);
  const Rgb c = rng.uniform() < 0.5 ? wood(rng) : paint(rng);
  appendBox(t.mesh, {-hx, 0.f, -hz}, {hx, h, hz - 0.02f}, c);
  for (int sgn = -1; sgn <= 1; sgn += 2) {  // two doors with handles
    const float x0 = sgn < 0 ? -hx + 0.01f : 0.005f, x1 = sgn < 0 ? -0.005f : hx - 0.01f;
    appendBox(t.mesh, {x0, 0.06f, hz - 0.02f}, {x1, h - 0.02f, hz}, darker(c, 0.92));
    const float hxp = sgn * 0.04f;
    appendBox(t.mesh, {hxp - 0.008f, 0.5f * h - 0.08f, hz}, {hxp + 0.008f, 0.5f * h + 0.08f, hz + 0.025f}, metal(rng));
  }
  t.support_height = h;
  t.support_half = {hx - 0.05f, hz - 0.05f};
}

void bookshelf(Template& t, Rng& rng) {
  const float hx = u(rng, 0.35f, 0.55f), hz = u(rng, 0.14f, 0.19f), h = u(rng, 1.2f, 2.0f), th = 0.02f;
  const Rgb c = rng.uniform() < 0.6 ? wood(rng) : paint(rng);
  appendBox(t.mesh, {-hx, 0.f, -hz}, {-hx + th, h, hz}, c);
  appendBox(t.mesh, {hx - th, 0.f, -hz}, {hx, h, hz}, c);
  appendBox(t.mesh, {-hx + th, 0.f, -hz}, {hx - th, h, -hz + 0.01f}, darker(c, 0.9));  // back panel
  const int shelves = std::max(3, static_cast<int>(h / 0.35f));
  for (int i = 0; i <= shelves; ++i) {
    const float y = i == 0 ? 0.f : i * (h - th) / shelves;
    appendBox(t.mesh, {-hx + th, y, -hz + 0.01f}, {hx - th, y + th, hz}, c);
    if (i == shelves) break;
    // books standing on the shelf (part of the bookshelf template)
    float x = -hx + th + 0.01f;
    const float room_h = (h - th) / shelves - th;
    while (true) {
      const float w = u(rng, 0.02f, 0.05f), bh = std::min(room_h - 0.02f, u(rng, 0.17f, 0.3f));
      if (x + w > hx - th - 0.01f || bh < 0.05f) break;
      if (rng.uniform() < 0.8)
        appendBox(t.mesh, {x, y + th, -hz + 0.02f}, {x + w, y + th + bh, -hz + 0.02f + u(rng, 0.14f, 2 * hz - 0.04f)}, fabric(rng));
      x += w + 0.003f;
    }
  }
}

void counter(Template& t, Rng& rng) {
  const float hx = u(rng, 0.75f, 1.3f), hz = u(rng, 0.3f, 0.32f), h = u(rng, 0.88f, 0.92f);
  const Rgb body = paint(rng), top = pick(rng, {{60, 60, 60}, {200, 200, 195}, {150, 120, 90}, {230, 230, 230}});
  appendBox(t.mesh, {-hx, 0.f, -hz}, {hx, 0.1f, hz - 0.07f}, darker(body, 0.6));  // recessed plinth
  appendBox(t.mesh, {-hx, 0.1f, -hz}, {hx, h - 0.04f, hz - 0.03f}, body);
  appendBox(t.mesh, {-hx, h - 0.04f, -hz}, {hx, h, hz}, top);
  const int doors = std::max(2, static_cast<int>(2 * hx / 0.5f));
  const float w = 2 * hx / doors;
  for (int i = 0; i < doors; ++i) {
    appendBox(t.mesh, {-hx + i * w + 0.004f, 0.12f, hz - 0.03f}, {-hx + (i + 1) * w - 0.004f, h - 0.06f, hz - 0.01f}, body);
    appendBox(t.mesh, {-hx + (i + 0.5f) * w - 0.05f, h - 0.12f, hz - 0.01f}, {-hx + (i + 0.5f) * w + 0.05f, h - 0.105f, hz + 0.01f}, metal(rng));
  }
  t.support_height = h;
  t.support_half = {hx - 0.1f, hz - 0.08f};
}

void door(Template& t, Rng& rng) {
  const float hx = u(rng, 0.4f, 0.46f), h = u(rng, 2.0f, 2.1f);
  const Rgb c = rng.uniform() < 0.5 ? wood(rng) : paint(rng), frame = paint(rng);
  appendBox(t.mesh, {-hx - 0.07f, 0.f, 0.f}, {-hx, h + 0.07f, 0.02f}, frame);
  appendBox(t.mesh, {hx, 0.f, 0.f}, {hx + 0.07f, h + 0.07f, 0.02f}, frame);
  appendBox(t.mesh, {-hx, h, 0.f}, {hx, h + 0.07f, 0.02f}, frame);
  appendBox(t.mesh, {-hx + 0.005f, 0.01f, 0.f}, {hx - 0.005f, h - 0.005f, 0.04f}, c);
  appendBox(t.mesh, {hx - 0.14f, 1.0f, 0.04f}, {hx - 0.06f, 1.03f, 0.1f}, metal(rng));  // handle
}

void window(Template& t, Rng& rng) {
  const float hx = u(rng, 0.45f, 0.9f), h = u(rng, 1.0f, 1.4f);
  const Rgb frame = paint(rng), pane = pick(rng, {{150, 180, 200}, {170, 190, 210}}, 5.0);
  appendBox(t.mesh, {-hx - 0.05f, -0.04f, 0.f}, {hx + 0.05f, 0.f, 0.12f}, frame);  // sill
  appendBox(t.mesh, {-hx, 0.f, 0.f}, {-hx + 0.06f, h, 0.05f}, frame);
  appendBox(t.mesh, {hx - 0.06f, 0.f, 0.f}, {hx, h, 0.05f}, frame);
  appendBox(t.mesh, {-hx + 0.06f, h - 0.06f, 0.f}, {hx - 0.06f, h, 0.05f}, frame);
  appendBox(t.mesh, {-hx + 0.06f, 0.f, 0.f}, {hx - 0.06f, 0.06f, 0.05f}, frame);
  appendBox(t.mesh, {-0.025f, 0.06f, 0.f}, {0.025f, h - 0.06f, 0.04f}, frame);  // mullion
  appendBox(t.mesh, {-hx + 0.06f, 0.06f, 0.f}, {hx - 0.06f, h - 0.06f, 0.01f}, pane);
}

void picture(Template& t, Rng& rng) {
  const float hx = u(rng, 0.2f, 0.5f), h = u(rng, 0.3f, 0.7f);
  appendBox(t.mesh, {-hx, 0.f, 0.f}, {hx, h, 0.025f}, pick(rng, {{40, 40, 40}, {150, 110, 60}, {230, 230, 230}}));
  appendBox(t.mesh, {-hx + 0.03f, 0.03f, 0.025f}, {hx - 0.03f, h - 0.03f, 0.03f}, pick(rng, {{90, 120, 160}, {180, 140, 90}, {120, 160, 110}, {200, 90, 70}}, 20.0));
}


// ---- Props and fittings of real rooms ----

Rgb plastic(Rng& rng) {
  return pick(rng, {{200, 40, 40}, {40, 90, 170}, {40, 140, 70}, {230, 200, 60}, {240, 240, 240}, {30, 30, 30}, {120, 60, 140}}, 12.0);
}

void bottle(Template& t, Rng& rng) {
  const float r = u(rng, 0.03f, 0.045f), h = u(rng, 0.16f, 0.28f);
  const Rgb c = pick(rng, {{60, 130, 80}, {140, 90, 40}, {200, 220, 230}, {40, 80, 160}, {220, 220, 220}}, 10.0);
  appendCylinder(t.mesh, {0.f, 0.f, 0.f}, r, 0.7f * h, 12, c);
  appendCylinder(t.mesh, {0.f, 0.7f * h, 0.f}, 0.4f * r, 0.3f * h, 8, darker(c, 0.8));
}

void cup(Template& t, Rng& rng) {
  const float r = u(rng, 0.035f, 0.05f), h = u(rng, 0.08f, 0.12f);
  const Rgb c = plastic(rng);
  appendCylinder(t.mesh, {0.f, 0.f, 0.f}, r, h, 12, c);
  appendBox(t.mesh, {r - 0.005f, 0.3f * h, -0.006f}, {r + 0.03f, 0.8f * h, 0.006f}, c);  // handle
}

void monitor(Template& t, Rng& rng) {
  const float hx = u(rng, 0.26f, 0.34f), h = u(rng, 0.32f, 0.42f), stem = u(rng, 0.1f, 0.14f);
  const Rgb body = metal(rng), screen = {25, 25, 30};
  appendBox(t.mesh, {-0.1f, 0.f, -0.09f}, {0.1f, 0.015f, 0.09f}, body);       // foot
  appendBox(t.mesh, {-0.025f, 0.015f, -0.04f}, {0.025f, stem + 0.05f, -0.015f}, body);
  appendBox(t.mesh, {-hx, stem, -0.015f}, {hx, stem + h, 0.015f}, body);        // housing
  appendBox(t.mesh, {-hx + 0.01f, stem + 0.01f, 0.015f}, {hx - 0.01f, stem + h - 0.01f, 0.02f}, screen);
}

void keyboard(Template& t, Rng& rng) {
  const float hx = u(rng, 0.2f, 0.23f), hz = u(rng, 0.06f, 0.08f);
  const Rgb c = pick(rng, {{30, 30, 30}, {220, 220, 220}, {90, 90, 95}}, 6.0);
  appendBox(t.mesh, {-hx, 0.f, -hz}, {hx, 0.025f, hz}, c);
}

void pillow(Template& t, Rng& rng) {
  const float hx = u(rng, 0.24f, 0.34f), hz = u(rng, 0.2f, 0.27f), h = u(rng, 0.1f, 0.16f);
  const Rgb c = fabric(rng);
  appendBox(t.mesh, {-hx, 0.f, -hz}, {hx, h, hz}, c);
  appendBox(t.mesh, {-hx + 0.03f, h, -hz + 0.03f}, {hx - 0.03f, h + 0.02f, hz - 0.03f}, c);  // puffed middle
}

void bag(Template& t, Rng& rng) {
  const float hx = u(rng, 0.2f, 0.3f), hz = u(rng, 0.09f, 0.15f), h = u(rng, 0.32f, 0.48f);
  const Rgb c = pick(rng, {{40, 40, 45}, {120, 70, 40}, {60, 80, 130}, {150, 40, 40}, {90, 100, 70}}, 10.0);
  appendBox(t.mesh, {-hx, 0.f, -hz}, {hx, h, hz}, c);
  appendBox(t.mesh, {-0.6f * hx, h, -0.01f}, {-0.5f * hx, h + 0.1f, 0.01f}, darker(c));  // handle
  appendBox(t.mesh, {0.5f * hx, h, -0.01f}, {0.6f * hx, h + 0.1f, 0.01f}, darker(c));
  appendBox(t.mesh, {-0.6f * hx, h + 0.09f, -0.01f}, {0.6f * hx, h + 0.11f, 0.01f}, darker(c));
}

void towel(Template& t, Rng& rng) {
  const float hx = u(rng, 0.2f, 0.3f), hz = u(rng, 0.14f, 0.2f);
  const int n = 1 + static_cast<int>(rng.index(3));
  const Rgb c = pick(rng, {{245, 245, 245}, {200, 60, 60}, {70, 120, 180}, {230, 210, 160}}, 8.0);
  for (int i = 0; i < n; ++i) appendBox(t.mesh, {-hx, i * 0.04f, -hz}, {hx, (i + 1) * 0.04f - 0.002f, hz}, i % 2 ? darker(c, 0.92) : c);
}

void clothes(Template& t, Rng& rng) {
  const int n = 2 + static_cast<int>(rng.index(3));
  float y = 0.f;
  for (int i = 0; i < n; ++i) {
    const float hx = u(rng, 0.18f, 0.32f), hz = u(rng, 0.15f, 0.26f), th = u(rng, 0.03f, 0.06f);
    appendYawedBox(t.mesh, {u(rng, -0.05f, 0.05f), y + 0.5f * th, u(rng, -0.05f, 0.05f)}, {hx, 0.5f * th, hz}, u(rng, -0.6f, 0.6f), fabric(rng));
    y += th;
  }
}

void plant(Template& t, Rng& rng) {
  const bool big = rng.uniform() < 0.6;
  const float pr = big ? u(rng, 0.12f, 0.18f) : u(rng, 0.05f, 0.08f), ph = big ? u(rng, 0.25f, 0.35f) : u(rng, 0.08f, 0.12f);
  appendCylinder(t.mesh, {0.f, 0.f, 0.f}, pr, ph, 14, pick(rng, {{170, 90, 60}, {230, 230, 225}, {60, 60, 60}}, 8.0));
  const Rgb leaf = pick(rng, {{50, 120, 50}, {70, 140, 60}, {40, 100, 60}}, 12.0);
  const int clumps = 3 + static_cast<int>(rng.index(3));
  for (int i = 0; i < clumps; ++i) {
    const float a = 2 * kPi * i / clumps, d = 0.5f * pr;
    const float s = (big ? 0.12f : 0.05f) * u(rng, 0.8f, 1.2f);
    appendYawedBox(t.mesh, {d * std::cos(a), ph + s * u(rng, 0.8f, 2.f), d * std::sin(a)}, {s, s, s}, a, leaf);
  }
}

void bin(Template& t, Rng& rng) {
  const float r = u(rng, 0.15f, 0.2f), h = u(rng, 0.36f, 0.5f);
  appendCylinder(t.mesh, {0.f, 0.f, 0.f}, r, h, 16, pick(rng, {{60, 60, 60}, {200, 200, 200}, {60, 90, 140}, {40, 120, 60}}));
  appendCylinder(t.mesh, {0.f, h, 0.f}, r + 0.01f, 0.02f, 16, {50, 50, 50});  // rim
}

void television(Template& t, Rng& rng) {
  const float hx = u(rng, 0.45f, 0.7f), h = 2 * hx * 0.58f;
  appendBox(t.mesh, {-hx, 0.f, 0.f}, {hx, h, 0.05f}, {30, 30, 32});
  appendBox(t.mesh, {-hx + 0.015f, 0.015f, 0.05f}, {hx - 0.015f, h - 0.015f, 0.055f}, {12, 12, 15});
}

void whiteboard(Template& t, Rng& rng) {
  const float hx = u(rng, 0.6f, 1.0f), h = u(rng, 0.8f, 1.1f);
  appendBox(t.mesh, {-hx, 0.f, 0.f}, {hx, h, 0.02f}, {180, 180, 185});                      // frame
  appendBox(t.mesh, {-hx + 0.02f, 0.02f, 0.02f}, {hx - 0.02f, h - 0.02f, 0.025f}, {245, 245, 245});
  appendBox(t.mesh, {-hx + 0.1f, -0.03f, 0.f}, {hx - 0.1f, 0.f, 0.07f}, {170, 170, 175});   // pen tray
}

void sink(Template& t, Rng& rng) {
  const float hx = u(rng, 0.3f, 0.45f), hz = u(rng, 0.22f, 0.27f), h = u(rng, 0.8f, 0.88f);
  const Rgb body = paint(rng), basin = {235, 235, 238};
  appendBox(t.mesh, {-hx, 0.f, -hz}, {hx, h - 0.12f, hz - 0.02f}, body);
  // basin rim as four bars around a recessed bottom
  appendBox(t.mesh, {-hx, h - 0.12f, -hz}, {hx, h - 0.1f, hz}, basin);
  appendBox(t.mesh, {-hx, h - 0.1f, -hz}, {hx, h, -hz + 0.1f}, basin);
  appendBox(t.mesh, {-hx, h - 0.1f, hz - 0.05f}, {hx, h, hz}, basin);
  appendBox(t.mesh, {-hx, h - 0.1f, -hz + 0.1f}, {-hx + 0.05f, h, hz - 0.05f}, basin);
  appendBox(t.mesh, {hx - 0.05f, h - 0.1f, -hz + 0.1f}, {hx, h, hz - 0.05f}, basin);
  appendCylinder(t.mesh, {0.f, h, -hz + 0.05f}, 0.015f, 0.15f, 8, metal(rng));  // tap
}

void toilet(Template& t, Rng& rng) {
  const float w = u(rng, 0.18f, 0.2f), d = u(rng, 0.6f, 0.7f);
  const Rgb c = {240, 240, 242};
  appendBox(t.mesh, {-0.11f, 0.f, -0.5f * d + 0.2f}, {0.11f, 0.3f, 0.5f * d - 0.1f}, c);              // pedestal
  appendBox(t.mesh, {-w, 0.3f, -0.5f * d + 0.2f}, {w, 0.4f, 0.5f * d}, c);                            // bowl
  appendBox(t.mesh, {-w - 0.02f, 0.3f, -0.5f * d}, {w + 0.02f, u(rng, 0.75f, 0.85f), -0.5f * d + 0.2f}, c);  // tank
  appendBox(t.mesh, {-w, 0.4f, -0.5f * d + 0.2f}, {w, 0.42f, 0.5f * d}, {225, 225, 228});            // seat
}

void bathtub(Template& t, Rng& rng) {
  const float hx = u(rng, 0.75f, 0.85f), hz = u(rng, 0.34f, 0.4f), h = u(rng, 0.5f, 0.58f), wall = 0.07f;
  const Rgb c = {238, 238, 240};
  appendBox(t.mesh, {-hx, 0.f, -hz}, {hx, 0.12f, hz}, c);  // bottom
  appendBox(t.mesh, {-hx, 0.12f, -hz}, {hx, h, -hz + wall}, c);
  appendBox(t.mesh, {-hx, 0.12f, hz - wall}, {hx, h, hz}, c);
  appendBox(t.mesh, {-hx, 0.12f, -hz + wall}, {-hx + wall, h, hz - wall}, c);
  appendBox(t.mesh, {hx - wall, 0.12f, -hz + wall}, {hx, h, hz - wall}, c);
  appendCylinder(t.mesh, {hx - 0.15f, h, -hz + 0.035f}, 0.015f, 0.12f, 8, metal(rng));  // tap
}

void refrigerator(Template& t, Rng& rng) {
  const float hx = u(rng, 0.3f, 0.45f), hz = u(rng, 0.3f, 0.35f), h = u(rng, 1.6f, 1.9f);
  const Rgb c = pick(rng, {{235, 235, 235}, {190, 190, 195}, {60, 60, 60}}, 5.0);
  appendBox(t.mesh, {-hx, 0.f, -hz}, {hx, h, hz - 0.04f}, c);
  const float split = u(rng, 0.55f, 0.65f) * h;
  appendBox(t.mesh, {-hx + 0.005f, 0.02f, hz - 0.04f}, {hx - 0.005f, split - 0.005f, hz}, darker(c, 0.95));
  appendBox(t.mesh, {-hx + 0.005f, split + 0.005f, hz - 0.04f}, {hx - 0.005f, h - 0.01f, hz}, darker(c, 0.95));
  appendBox(t.mesh, {hx - 0.08f, split - 0.4f, hz}, {hx - 0.06f, split - 0.1f, hz + 0.03f}, metal(rng));
  appendBox(t.mesh, {hx - 0.08f, split + 0.1f, hz}, {hx - 0.06f, split + 0.4f, hz + 0.03f}, metal(rng));
}

void shelves(Template& t, Rng& rng) {
  const float hx = u(rng, 0.4f, 0.6f), hz = u(rng, 0.18f, 0.24f), th = 0.025f;
  const int boards = 3 + static_cast<int>(rng.index(2));
  const float gap = u(rng, 0.36f, 0.42f), h = 0.08f + boards * gap;
  const Rgb post = rng.uniform() < 0.5 ? metal(rng) : wood(rng), board = rng.uniform() < 0.5 ? wood(rng) : paint(rng);
  for (int i = 0; i < 4; ++i) {
    const float x = (i & 1) ? hx - 0.03f : -hx, z = (i & 2) ? hz - 0.03f : -hz;
    appendBox(t.mesh, {x, 0.f, z}, {x + 0.03f, h, z + 0.03f}, post);
  }
  for (int i = 0; i < boards; ++i) {
    const float y = 0.08f + i * gap;
    appendBox(t.mesh, {-hx, y - th, -hz}, {hx, y, hz}, board);
    if (i + 1 < boards) t.shelf_levels.push_back(y);
  }
  t.support_height = 0.08f + (boards - 1) * gap;
  t.support_half = {hx - 0.06f, hz - 0.04f};
  t.shelf_clearance = gap - th - 0.02f;
}

void clutter(Template& t, Rng& rng) {
  // a few loose pieces leaning together: cables, a crate, a folded mat, a stack of paper
  const int n = 2 + static_cast<int>(rng.index(3));
  float y = 0.f;
  for (int i = 0; i < n; ++i) {
    const float hx = u(rng, 0.12f, 0.35f), hz = u(rng, 0.1f, 0.28f), h = u(rng, 0.04f, 0.22f);
    const Rgb c = rng.uniform() < 0.5 ? plastic(rng) : pick(rng, {{150, 140, 130}, {90, 80, 70}, {200, 195, 185}}, 15.0);
    appendYawedBox(t.mesh, {u(rng, -0.06f, 0.06f), y + 0.5f * h, u(rng, -0.06f, 0.06f)}, {hx, 0.5f * h, hz}, u(rng, -kPi, kPi), c);
    y += h;
  }
}

}  // namespace

bool isPropKind(Kind kind) {
  switch (kind) {
    case Kind::kBottle:
    case Kind::kCup:
    case Kind::kMonitor:
    case Kind::kKeyboard:
    case Kind::kPillow:
    case Kind::kTowel:
    case Kind::kClothes: return true;
    default: return false;
  }
}

std::int32_t classOf(Kind kind) {
  switch (kind) {
    case Kind::kChairFourLeg:
    case Kind::kChairSpindle:
    case Kind::kChairOffice: return 5;
    case Kind::kTable:
    case Kind::kCoffeeTable: return 7;
    case Kind::kDesk: return 14;
    case Kind::kSofa: return 6;
    case Kind::kBed: return 4;
    case Kind::kNightStand: return 32;
    case Kind::kTableLamp:
    case Kind::kFloorLamp: return 35;
    case Kind::kBox: return 29;
    case Kind::kBooks: return 23;
    case Kind::kOtherFurniture: return 39;
    case Kind::kCabinet: return 3;
    case Kind::kBookshelf: return 10;
    case Kind::kCounter: return 12;
    case Kind::kDoor: return 8;
    case Kind::kWindow: return 9;
    case Kind::kPicture: return 11;
    case Kind::kBottle:
    case Kind::kCup:
    case Kind::kMonitor:
    case Kind::kKeyboard:
    case Kind::kPlant: return 40;
    case Kind::kPillow: return 18;
    case Kind::kBag: return 37;
    case Kind::kTowel: return 27;
    case Kind::kClothes: return 21;
    case Kind::kBin: return 39;
    case Kind::kTelevision: return 25;
    case Kind::kWhiteboard: return 30;
    case Kind::kSink: return 34;
    case Kind::kToilet: return 33;
    case Kind::kBathtub: return 36;
    case Kind::kRefrigerator: return 24;
    case Kind::kShelves: return 15;
    case Kind::kClutter: return 0;
    case Kind::kWallBlock: return 1;
  }
  return 0;
}

bool isStaticKind(Kind kind) {
  switch (kind) {
    case Kind::kCabinet:
    case Kind::kBookshelf:
    case Kind::kCounter:
    case Kind::kDoor:
    case Kind::kWindow:
    case Kind::kPicture:
    case Kind::kTelevision:
    case Kind::kWhiteboard:
    case Kind::kSink:
    case Kind::kToilet:
    case Kind::kBathtub:
    case Kind::kRefrigerator:
    case Kind::kShelves:
    case Kind::kWallBlock: return true;
    default: return false;
  }
}

const char* kindName(Kind kind) {
  switch (kind) {
    case Kind::kChairFourLeg: return "chair.four_leg";
    case Kind::kChairSpindle: return "chair.spindle";
    case Kind::kChairOffice: return "chair.office";
    case Kind::kTable: return "table";
    case Kind::kCoffeeTable: return "table.coffee";
    case Kind::kDesk: return "desk";
    case Kind::kSofa: return "sofa";
    case Kind::kBed: return "bed";
    case Kind::kNightStand: return "night_stand";
    case Kind::kTableLamp: return "lamp.table";
    case Kind::kFloorLamp: return "lamp.floor";
    case Kind::kBox: return "box";
    case Kind::kBooks: return "books";
    case Kind::kOtherFurniture: return "otherfurniture";
    case Kind::kCabinet: return "cabinet";
    case Kind::kBookshelf: return "bookshelf";
    case Kind::kCounter: return "counter";
    case Kind::kDoor: return "door";
    case Kind::kWindow: return "window";
    case Kind::kPicture: return "picture";
    case Kind::kBottle: return "bottle";
    case Kind::kCup: return "cup";
    case Kind::kMonitor: return "monitor";
    case Kind::kKeyboard: return "keyboard";
    case Kind::kPillow: return "pillow";
    case Kind::kBag: return "bag";
    case Kind::kTowel: return "towel";
    case Kind::kClothes: return "clothes";
    case Kind::kPlant: return "plant";
    case Kind::kBin: return "bin";
    case Kind::kTelevision: return "television";
    case Kind::kWhiteboard: return "whiteboard";
    case Kind::kSink: return "sink";
    case Kind::kToilet: return "toilet";
    case Kind::kBathtub: return "bathtub";
    case Kind::kRefrigerator: return "refrigerator";
    case Kind::kShelves: return "shelves";
    case Kind::kClutter: return "clutter";
    case Kind::kWallBlock: return "wall.block";
  }
  return "?";
}

Template makeTemplate(Kind kind, Rng& rng, const std::string& name) {
  Template t;
  t.name = name;
  t.kind = kind;
  t.class_id = classOf(kind);
  t.is_static = isStaticKind(kind);
  switch (kind) {
    case Kind::kChairFourLeg: chairFourLeg(t, rng); break;
    case Kind::kChairSpindle: chairSpindle(t, rng); break;
    case Kind::kChairOffice: chairOffice(t, rng); break;
    case Kind::kTable: diningTable(t, rng); break;
    case Kind::kCoffeeTable: coffeeTable(t, rng); break;
    case Kind::kDesk: desk(t, rng); break;
    case Kind::kSofa: sofa(t, rng); break;
    case Kind::kBed: bed(t, rng); break;
    case Kind::kNightStand: nightStand(t, rng); break;
    case Kind::kTableLamp: tableLamp(t, rng); break;
    case Kind::kFloorLamp: floorLamp(t, rng); break;
    case Kind::kBox: box(t, rng, rng.uniform() < 0.3); break;
    case Kind::kBooks: books(t, rng); break;
    case Kind::kOtherFurniture: otherFurniture(t, rng); break;
    case Kind::kCabinet: cabinet(t, rng); break;
    case Kind::kBookshelf: bookshelf(t, rng); break;
    case Kind::kCounter: counter(t, rng); break;
    case Kind::kDoor: door(t, rng); break;
    case Kind::kWindow: window(t, rng); break;
    case Kind::kPicture: picture(t, rng); break;
    case Kind::kBottle: bottle(t, rng); break;
    case Kind::kCup: cup(t, rng); break;
    case Kind::kMonitor: monitor(t, rng); break;
    case Kind::kKeyboard: keyboard(t, rng); break;
    case Kind::kPillow: pillow(t, rng); break;
    case Kind::kBag: bag(t, rng); break;
    case Kind::kTowel: towel(t, rng); break;
    case Kind::kClothes: clothes(t, rng); break;
    case Kind::kPlant: plant(t, rng); break;
    case Kind::kBin: bin(t, rng); break;
    case Kind::kTelevision: television(t, rng); break;
    case Kind::kWhiteboard: whiteboard(t, rng); break;
    case Kind::kSink: sink(t, rng); break;
    case Kind::kToilet: toilet(t, rng); break;
    case Kind::kBathtub: bathtub(t, rng); break;
    case Kind::kRefrigerator: refrigerator(t, rng); break;
    case Kind::kShelves: shelves(t, rng); break;
    case Kind::kClutter: clutter(t, rng); break;
    case Kind::kWallBlock: throw InvalidArgument("makeTemplate: a wall block is made by makeWallBlock");
  }
  t.bounds = boundsOf(t.mesh.vertices.positions);
  return t;
}

Template makeWall(float length, float height, float thickness, Rgb color, const std::string& name) {
  Template t;
  t.name = name;
  t.kind = Kind::kPicture;  // unused for structure; class and static flag below are what count
  t.class_id = 1;
  t.is_static = true;
  appendBox(t.mesh, {-0.5f * length, 0.f, -thickness}, {0.5f * length, height, 0.f}, color);
  t.bounds = boundsOf(t.mesh.vertices.positions);
  return t;
}

Template makeFloor(float half_x, float half_z, float thickness, Rgb color, const std::string& name) {
  Template t;
  t.name = name;
  t.kind = Kind::kPicture;
  t.class_id = 2;
  t.is_static = true;
  appendBox(t.mesh, {-half_x, -thickness, -half_z}, {half_x, 0.f, half_z}, color);
  t.bounds = boundsOf(t.mesh.vertices.positions);
  return t;
}

Template makeWallBlock(float half_x, float half_z, float height, Rgb color, const std::string& name) {
  Template t;
  t.name = name;
  t.kind = Kind::kWallBlock;
  t.class_id = 1;
  t.is_static = true;
  appendBox(t.mesh, {-half_x, 0.f, -half_z}, {half_x, height, half_z}, color);
  t.bounds = boundsOf(t.mesh.vertices.positions);
  return t;
}

void appendBox(TriangleMesh& mesh, const Vec3f& min, const Vec3f& max, Rgb color) {
  if (!((min.array() < max.array()).all())) throw InvalidArgument("appendBox: min must be below max on every axis");
  Vec3f c[8];
  for (int i = 0; i < 8; ++i) c[i] = Vec3f((i & 1) ? max.x() : min.x(), (i & 2) ? max.y() : min.y(), (i & 4) ? max.z() : min.z());
  appendCorners(mesh, c, color);
}

void appendYawedBox(TriangleMesh& mesh, const Vec3f& center, const Vec3f& half, float yaw, Rgb color) {
  const Pose p = Pose::floor(center.x(), center.z(), yaw, center.y());
  Vec3f c[8];
  for (int i = 0; i < 8; ++i)
    c[i] = p.apply(Vec3f((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(), (i & 4) ? half.z() : -half.z()));
  appendCorners(mesh, c, color);
}

void appendCylinder(TriangleMesh& mesh, const Vec3f& base, float radius, float height, int segments, Rgb color) {
  if (segments < 3 || !(radius > 0.f) || !(height > 0.f)) throw InvalidArgument("appendCylinder: needs radius, height > 0 and >= 3 segments");
  const auto b = static_cast<std::uint32_t>(mesh.vertices.size());
  const auto n = static_cast<std::uint32_t>(segments);
  for (std::uint32_t i = 0; i < n; ++i) {
    const float a = 2 * kPi * static_cast<float>(i) / static_cast<float>(n);
    const Vec3f off(radius * std::cos(a), 0.f, radius * std::sin(a));
    mesh.vertices.positions.push_back(base + off);
    mesh.vertices.positions.push_back(base + off + Vec3f(0.f, height, 0.f));
  }
  mesh.vertices.positions.push_back(base);
  mesh.vertices.positions.push_back(base + Vec3f(0.f, height, 0.f));
  mesh.vertices.colors.resize(mesh.vertices.positions.size(), color);
  const std::uint32_t cb = b + 2 * n, ct = cb + 1;
  // Angle grows from +X towards +Z; seen from outside (radially) with +Y up, the counter-clockwise order of
  // a side quad (bottom i, bottom j, top j, top i) is bottom i -> top i -> top j.
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t j = (i + 1) % n;
    const std::uint32_t bi = b + 2 * i, ti = bi + 1, bj = b + 2 * j, tj = bj + 1;
    mesh.faces.push_back({bi, ti, tj});
    mesh.faces.push_back({bi, tj, bj});
    mesh.faces.push_back({cb, bi, bj});  // bottom cap, facing -Y
    mesh.faces.push_back({ct, tj, ti});  // top cap, facing +Y
  }
}

void appendTransformed(TriangleMesh& mesh, const TriangleMesh& src, const Pose& pose) {
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  const bool first = mesh.vertices.empty();
  auto& dst = mesh.vertices;
  const auto& s = src.vertices;
  for (const auto& p : s.positions) dst.positions.push_back(pose.apply(p));
  auto copy = [&](auto& d, const auto& v) {
    if (!first && !d.empty() && v.empty()) throw InvalidArgument("appendTransformed: source lacks an attribute the mesh has");
    if (first || !d.empty()) d.insert(d.end(), v.begin(), v.end());
  };
  if (s.hasNormals()) {
    if (first || dst.hasNormals())
      for (const auto& n : s.normals) dst.normals.push_back(pose.rotate(n));
  }
  copy(dst.colors, s.colors);
  copy(dst.radius, s.radius);
  copy(dst.class_id, s.class_id);
  copy(dst.instance_id, s.instance_id);
  for (const auto& f : src.faces) mesh.faces.push_back({base + f[0], base + f[1], base + f[2]});
}

}  // namespace rescan::synth
