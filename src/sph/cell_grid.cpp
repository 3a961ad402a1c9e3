#include "sph/cell_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"

namespace gcturb::sph {

ImageShifts::ImageShifts(const Box& box) {
  for (int sz = -1; sz <= 1; ++sz)
    for (int sy = -1; sy <= 1; ++sy)
      for (int sx = -1; sx <= 1; ++sx)
        shift[image_code(sx, sy, sz)] =
            box.periodic ? Vec3{sx * box.length[0], sy * box.length[1], sz * box.length[2]} : Vec3{};
}

namespace {

std::string describe(std::size_t i, const Vec3& x) {
  std::ostringstream o;
  o.precision(17);
  o << "gas particle " << i << " at (" << x.x << ", " << x.y << ", " << x.z << ")";
  return o.str();
}

}  // namespace

SearchLimits search_limits(const std::vector<Vec3>& positions, const Box& box) {
  const std::size_t n = positions.size();
  if (n > kMaxIndex)
    throw Error("SPH neighbour search: " + std::to_string(n) + " gas particles on one rank, more than the " +
                std::to_string(kMaxIndex) + " a neighbour list can index");
  if (box.periodic)
    for (int k = 0; k < 3; ++k)
      if (!(box.length[k] > 0))
        throw Error("SPH neighbour search: a periodic box needs BoxSize > 0 in x, y and z");

  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::numeric_limits<double>::max();
    hi[k] = std::numeric_limits<double>::lowest();
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& x = positions[i];
    if (!is_finite(x)) throw Error("SPH neighbour search: " + describe(i, x) + ": the position is not finite");
    for (int k = 0; k < 3; ++k) {
      if (box.periodic && !(x[k] >= 0 && x[k] < box.length[k]))
        throw Error("SPH neighbour search: " + describe(i, x) + " lies outside the periodic box [0, BoxSize)");
      lo[k] = std::min(lo[k], x[k]);
      hi[k] = std::max(hi[k], x[k]);
    }
  }
  SearchLimits s;
  for (int k = 0; k < 3; ++k) {
    if (box.periodic) {
      s.origin[k] = 0;
      s.extent[k] = box.length[k];
    } else {
      s.origin[k] = n > 0 ? lo[k] : 0;
      s.extent[k] = n > 0 ? hi[k] - lo[k] : 0;
    }
  }
  if (box.periodic) {
    // Images s in {-1, 0, 1} cover every particle within a radius below the box length.
    s.max_radius = box.min_length() * (1.0 - 1e-12);
    s.useful_radius = s.max_radius;
  } else {
    s.max_radius = std::numeric_limits<double>::infinity();
    // Twice the bounding-box diagonal: every particle is then within h/2 of every other.
    s.useful_radius =
        2.0 * std::sqrt(s.extent[0] * s.extent[0] + s.extent[1] * s.extent[1] + s.extent[2] * s.extent[2]);
  }
  return s;
}

CellGrid::CellGrid(const std::vector<Vec3>& positions, const Box& box, double cell_size)
    : box_(box), shifts_(box) {
  const std::size_t n = positions.size();
  const SearchLimits limits = search_limits(positions, box);
  const double* extent = limits.extent;
  for (int k = 0; k < 3; ++k) origin_[k] = limits.origin[k];
  max_radius_ = limits.max_radius;
  useful_radius_ = limits.useful_radius;

  // About two particles per cell: a search of radius ~h with 64 neighbours then visits
  // ~6^3 cells of which most hold candidates, and the candidates outside the ball stay few.
  const double max_extent = std::max({extent[0], extent[1], extent[2]});
  if (!(cell_size > 0)) {
    const double volume = extent[0] * extent[1] * extent[2];
    if (volume > 0 && n > 0)
      cell_size = std::cbrt(2.0 * volume / static_cast<double>(n));
    else
      cell_size = max_extent > 0 ? max_extent / std::max(1.0, std::cbrt(static_cast<double>(n))) : 1.0;
  }
  const double max_cells = 4.0 * static_cast<double>(n) + 64.0;
  for (;;) {
    double total = 1;
    for (int k = 0; k < 3; ++k) {
      if (box.periodic)
        n_[k] = std::max(1, static_cast<int>(std::floor(extent[k] / cell_size)));
      else
        n_[k] = extent[k] > 0 ? std::max(1, static_cast<int>(std::ceil(extent[k] / cell_size))) : 1;
      cell_[k] = extent[k] > 0 ? extent[k] / n_[k] : cell_size;
      inv_cell_[k] = 1.0 / cell_[k];
      total *= n_[k];
    }
    if (total <= max_cells) break;
    cell_size *= 1.25;
  }

  // Counting sort into cells (x fastest).
  const std::size_t n_cells = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
  std::vector<std::uint32_t> cell_of(n);
  cell_start_.assign(n_cells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    for (int k = 0; k < 3; ++k) {
      c[k] = static_cast<int>((positions[i][k] - origin_[k]) * inv_cell_[k]);
      c[k] = std::clamp(c[k], 0, n_[k] - 1);
    }
    cell_of[i] = static_cast<std::uint32_t>(c[0] + n_[0] * (c[1] + static_cast<std::size_t>(n_[1]) * c[2]));
    ++cell_start_[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < n_cells; ++c) cell_start_[c + 1] += cell_start_[c];
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  x_.resize(n); y_.resize(n); z_.resize(n); index_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t slot = fill[cell_of[i]]++;
    x_[slot] = positions[i].x;
    y_[slot] = positions[i].y;
    z_[slot] = positions[i].z;
    index_[slot] = static_cast<std::uint32_t>(i);
  }
}

double CellGrid::spacing_at(const Vec3& x) const {
  // Over the 3 x 3 x 3 cells around x (wrapped in periodic directions), so that the guess
  // does not jump with the one or two particles a single cell happens to hold.
  int c[3];
  for (int k = 0; k < 3; ++k)
    c[k] = std::clamp(static_cast<int>(std::floor((x[k] - origin_[k]) * inv_cell_[k])), 0, n_[k] - 1);
  double count = 0, cells = 0;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        int k[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
        bool inside = true;
        for (int d = 0; d < 3; ++d) {
          if (box_.periodic) k[d] = (k[d] % n_[d] + n_[d]) % n_[d];
          else inside = inside && k[d] >= 0 && k[d] < n_[d];
        }
        if (!inside) continue;
        const std::size_t cell = k[0] + n_[0] * (k[1] + static_cast<std::size_t>(n_[1]) * k[2]);
        count += cell_start_[cell + 1] - cell_start_[cell];
        cells += 1;
      }
  return std::cbrt(cells * cell_[0] * cell_[1] * cell_[2] / std::max(1.0, count));
}

namespace {

// The image of periodic cell index k in [-n, 2n): -1, 0 or 1.
inline int image_of(int k, int n) { return k < 0 ? -1 : (k >= n ? 1 : 0); }

}  // namespace

// Visits every run of contiguous particle slots whose cells lie within `radius` of the box
// [lo, hi] (a point for find()): rows of cells along x outside the ball's chord are skipped.
// visit(first, last, image code, shift) per run.
template <class Visit>
void CellGrid::walk(const Vec3& lo, const Vec3& hi, double radius, Visit&& visit) const {
  if (x_.empty() || !(radius > 0)) return;
  if (radius > max_radius_)
    throw Error("SPH neighbour grid: search radius " + std::to_string(radius) +
                " reaches beyond the periodic box (the smoothing length must stay below the box length)");
  const double r2max = radius * radius;
  int k_lo[3], k_hi[3];
  for (int k = 0; k < 3; ++k) {
    k_lo[k] = static_cast<int>(std::floor((lo[k] - radius - origin_[k]) * inv_cell_[k]));
    k_hi[k] = static_cast<int>(std::floor((hi[k] + radius - origin_[k]) * inv_cell_[k]));
    if (box_.periodic) {
      k_lo[k] = std::max(k_lo[k], -n_[k]);
      k_hi[k] = std::min(k_hi[k], 2 * n_[k] - 1);
    } else {
      k_lo[k] = std::max(k_lo[k], 0);
      k_hi[k] = std::min(k_hi[k], n_[k] - 1);
      if (k_lo[k] > k_hi[k]) return;
    }
  }
  // Distance from the box to the slab of cells k along direction d (0 if they overlap).
  auto slab_distance = [&](int d, int k) {
    const double s_lo = origin_[d] + k * cell_[d], s_hi = s_lo + cell_[d];
    return std::max({0.0, s_lo - hi[d], lo[d] - s_hi});
  };
  const bool periodic = box_.periodic;
  for (int kz = k_lo[2]; kz <= k_hi[2]; ++kz) {
    const double ez = slab_distance(2, kz), ez2 = ez * ez;
    if (ez2 >= r2max) continue;
    const int mz = periodic ? image_of(kz, n_[2]) : 0, cz = kz - mz * n_[2];
    for (int ky = k_lo[1]; ky <= k_hi[1]; ++ky) {
      const double ey = slab_distance(1, ky), eyz2 = ey * ey + ez2;
      if (eyz2 >= r2max) continue;
      const int my = periodic ? image_of(ky, n_[1]) : 0, cy = ky - my * n_[1];
      const std::size_t row = static_cast<std::size_t>(n_[0]) * (cy + static_cast<std::size_t>(n_[1]) * cz);
      const double chord = std::sqrt(r2max - eyz2);
      const int kx_lo = std::max(k_lo[0], static_cast<int>(std::floor((lo.x - chord - origin_[0]) * inv_cell_[0])));
      const int kx_hi = std::min(k_hi[0], static_cast<int>(std::floor((hi.x + chord - origin_[0]) * inv_cell_[0])));
      // The x range splits into runs of one image each; each run is contiguous in memory.
      for (int kx = kx_lo; kx <= kx_hi;) {
        const int mx = periodic ? image_of(kx, n_[0]) : 0;
        const int run_end = std::min(kx_hi, (mx + 1) * n_[0] - 1);
        const int cx0 = kx - mx * n_[0], cx1 = run_end - mx * n_[0];
        kx = run_end + 1;
        const std::uint32_t first = cell_start_[row + cx0], last = cell_start_[row + cx1 + 1];
        if (first == last) continue;
        const int code = image_code(mx, my, mz);
        visit(first, last, code, shifts_.shift[code]);
      }
    }
  }
}

void CellGrid::find(const Vec3& center, double radius, Candidates& out) const {
  const double r2max = radius * radius;
  walk(center, center, radius, [&](std::uint32_t first, std::uint32_t last, int code, const Vec3& s) {
    const std::uint32_t image = static_cast<std::uint32_t>(code) << kImageShiftBits;
    out.reserve_more(last - first);
    const double* __restrict xs = x_.data();
    const double* __restrict ys = y_.data();
    const double* __restrict zs = z_.data();
    const std::uint32_t* __restrict idx = index_.data();
    std::uint32_t* __restrict op = out.packed.data();
    double* __restrict odx = out.dx.data();
    double* __restrict ody = out.dy.data();
    double* __restrict odz = out.dz.data();
    double* __restrict or2 = out.r2.data();
    std::size_t m = out.n;
    for (std::uint32_t p = first; p < last; ++p) {
      // d = x_i - (x_j + s L), the one form every SPH pass uses.
      const double dx = center.x - (xs[p] + s.x), dy = center.y - (ys[p] + s.y), dz = center.z - (zs[p] + s.z);
      const double r2 = dx * dx + dy * dy + dz * dz;
      op[m] = idx[p] | image;  // branch-free append: write always, advance when inside
      odx[m] = dx; ody[m] = dy; odz[m] = dz; or2[m] = r2;
      m += r2 < r2max;
    }
    out.n = m;
  });
}

void CellGrid::find_box(const Vec3& lo, const Vec3& hi, double radius, GroupCandidates& out) const {
  walk(lo, hi, radius, [&](std::uint32_t first, std::uint32_t last, int code, const Vec3& s) {
    const std::uint32_t image = static_cast<std::uint32_t>(code) << kImageShiftBits;
    out.reserve_more(last - first);
    const std::size_t m = out.n, len = last - first;
    const double* __restrict xs = x_.data() + first;
    const double* __restrict ys = y_.data() + first;
    const double* __restrict zs = z_.data() + first;
    const std::uint32_t* __restrict idx = index_.data() + first;
    std::uint32_t* __restrict op = out.packed.data() + m;
    double* __restrict ox = out.x.data() + m;
    double* __restrict oy = out.y.data() + m;
    double* __restrict oz = out.z.data() + m;
    for (std::size_t p = 0; p < len; ++p) {
      op[p] = idx[p] | image;
      ox[p] = xs[p] + s.x; oy[p] = ys[p] + s.y; oz[p] = zs[p] + s.z;  // image positions
    }
    out.n = m + len;
  });
}

}  // namespace gcturb::sph
