#include <warpcheck/flow/flow_field.h>

#include <cmath>

namespace warpcheck {

void FlowField::allocate(int w, int h, WithMask withMask) {
  width = w;
  height = h;
  u.assign(pixelCount(), NAN);
  v.assign(pixelCount(), NAN);
  mask.assign(withMask == WithMask::kYes ? pixelCount() : 0, uint8_t(PixelClass::Visible));
}

}  // namespace warpcheck
