#include "slurry/fluid/convection.hpp"

namespace slurry {

void convective_term(const FluidGrid& g, int d, double rho, const FaceVector& m, const FaceVector& u,
                     std::vector<double>& out) {
  std::size_t s[3];
  double h[3];
  for (int e = 0; e < 3; ++e) {
    s[e] = g.stride(e);
    h[e] = g.h(e);
  }
  const std::size_t sd = s[d];
  const std::vector<double>& ud = u[d];
  g.for_each(velocity_k_begin(g, d), velocity_k_end(g, d), [&](int, int, int, std::size_t P) {
    double c = 0.0;
    for (int e = 0; e < 3; ++e) {
      const std::size_t se = s[e];
      const std::vector<double>& me = m[e];
      double fp, fm;
      if (e == d) {  // through the cell centres above and below the face
        fp = 0.25 * (me[P] + me[P + sd]) * (ud[P] + ud[P + sd]);
        fm = 0.25 * (me[P - sd] + me[P]) * (ud[P - sd] + ud[P]);
      } else {  // through the edges
        fp = 0.25 * (me[P + se] + me[P + se - sd]) * (ud[P] + ud[P + se]);
        fm = 0.25 * (me[P] + me[P - sd]) * (ud[P - se] + ud[P]);
      }
      c += (fp - fm) / h[e];
    }
    out[P] = rho * c;
  });
}

}  // namespace slurry
