// The promises camera.h makes to SLAM systems: a Camera is cheap to copy, its const
// methods give the same answers from several threads at once, and project / unproject /
// undistort_pixel never allocate.
//
// The allocation check replaces the global operator new of this test binary with one
// that counts, on the calling thread only, while a AllocationCounter is alive.
#include "camcalib/camera.h"
#include "camcalib/models/models.h"  // the model structs, for their parameter indices

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <thread>
#include <type_traits>
#include <vector>

#include <gtest/gtest.h>

namespace {

thread_local bool g_counting = false;
thread_local long g_allocations = 0;

void* counted_malloc(std::size_t size) {
  if (g_counting) ++g_allocations;
  if (size == 0) size = 1;
  return std::malloc(size);
}

void* counted_aligned(std::size_t size, std::align_val_t alignment) {
  if (g_counting) ++g_allocations;
  const std::size_t align = static_cast<std::size_t>(alignment);
  // aligned_alloc wants a size that is a multiple of the alignment.
  const std::size_t rounded = (std::max<std::size_t>(size, 1) + align - 1) / align * align;
  return std::aligned_alloc(align, rounded);
}

}  // namespace

void* operator new(std::size_t size) {
  if (void* p = counted_malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  if (void* p = counted_malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return counted_malloc(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return counted_malloc(size);
}
void* operator new(std::size_t size, std::align_val_t alignment) {
  if (void* p = counted_aligned(size, alignment)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t alignment) {
  if (void* p = counted_aligned(size, alignment)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace camcalib {
namespace {

/// Counts the allocations of the current thread during its lifetime.
class AllocationCounter {
 public:
  AllocationCounter() {
    g_allocations = 0;
    g_counting = true;
  }
  ~AllocationCounter() { g_counting = false; }
  long count() const { return g_allocations; }
};

// A strongly distorted camera (OpenCV's left*.jpg sample: k1 about -0.27, k3 0.25).
Camera test_camera() {
  Intrinsics K;
  K.fx = 536.07;
  K.fy = 536.02;
  K.cx = 342.37;
  K.cy = 235.54;
  K.skew = 0.3;
  Distortion d;
  d.k1 = -0.265;
  d.k2 = -0.0467;
  d.k3 = 0.252;
  d.p1 = 0.00183;
  d.p2 = -0.000315;
  return Camera(K, d, 640, 480);
}

// Camera-frame points whose pixels fall inside the 640 x 480 image.
std::vector<Eigen::Vector3d> test_points() {
  std::vector<Eigen::Vector3d> points;
  for (int i = -6; i <= 6; ++i) {
    for (int j = -4; j <= 4; ++j) {
      const double depth = 0.5 + 0.1 * ((i + j + 10) % 7);
      points.emplace_back(0.045 * i * depth, 0.045 * j * depth, depth);
    }
  }
  return points;
}

struct Outputs {
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Matrix<double, 2, 3>> J_point;
  std::vector<ParamJacobian> J_params;
  std::vector<Eigen::Vector3d> bearings;
  std::vector<Eigen::Vector2d> undistorted;
  bool all_ok = true;
};

Outputs run(const Camera& camera, const std::vector<Eigen::Vector3d>& points) {
  Outputs out;
  out.pixels.resize(points.size());
  out.J_point.resize(points.size());
  out.J_params.resize(points.size());
  out.bearings.resize(points.size());
  out.undistorted.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    out.all_ok &= camera.project(points[i], &out.pixels[i], &out.J_point[i], &out.J_params[i]);
    out.all_ok &= camera.unproject(out.pixels[i], &out.bearings[i]);
    out.all_ok &= camera.undistort_pixel(out.pixels[i], &out.undistorted[i]);
  }
  return out;
}

TEST(CameraApiTest, IsCheapToCopy) {
  // Eigen's copy constructor is not declared noexcept, but copying inline doubles cannot
  // throw; ProjectUnprojectAndUndistortNeverAllocate checks that a copy does not allocate.
  static_assert(std::is_copy_constructible_v<Camera>);
  static_assert(std::is_copy_assignable_v<Camera>);
  static_assert(std::is_nothrow_move_constructible_v<Camera>);
  static_assert(std::is_nothrow_destructible_v<Camera>);
  // At most 16 parameters inline, their count, the valid angle, the image size and the
  // model: nothing on the heap.
  static_assert(sizeof(Camera) <= 176);
  EXPECT_LE(sizeof(Camera), 176u);
}

TEST(CameraApiTest, CopiesAreIndependentAndEqual) {
  const Camera original = test_camera();
  Camera copy = original;
  EXPECT_EQ(copy.params(), original.params());
  EXPECT_EQ(copy.image_width(), 640);
  EXPECT_EQ(copy.image_height(), 480);

  const Eigen::Vector3d p(0.1, -0.05, 1.2);
  Eigen::Vector2d a, b;
  ASSERT_TRUE(original.project(p, &a));
  ASSERT_TRUE(copy.project(p, &b));
  EXPECT_EQ(a, b);

  copy.set_param(kFx, copy.params()[kFx] + 10.0);
  copy.set_image_size(320, 240);
  EXPECT_EQ(original.params()[kFx], 536.07);
  EXPECT_EQ(original.image_width(), 640);
  ASSERT_TRUE(copy.project(p, &b));
  EXPECT_NE(a.x(), b.x());

  Camera assigned;
  assigned = original;
  EXPECT_EQ(assigned.params(), original.params());
  Camera moved = std::move(assigned);
  EXPECT_EQ(moved.params(), original.params());
}

// Coefficients not given are the model's initial ones, not 0 (ds with alpha 0 and eucm
// with beta 0 would be other cameras).
TEST(CameraApiTest, MissingCoefficientsAreTheModelsInitialOnes) {
  CameraParams head(5);
  head << 400.0, 400.0, 320.0, 240.0, 0.0;
  const Camera ds(CameraModel::kDoubleSphere, head);
  EXPECT_EQ(ds.params()[DoubleSphereModel::kXi], 0.0);
  EXPECT_EQ(ds.params()[DoubleSphereModel::kAlpha], 0.5);
  const Camera eucm(CameraModel::kEucm, head);
  EXPECT_EQ(eucm.params()[EucmModel::kAlpha], 0.5);
  EXPECT_EQ(eucm.params()[EucmModel::kBeta], 1.0);
  CameraParams some(6);
  some << 400.0, 400.0, 320.0, 240.0, 0.0, 0.2;  // xi given, alpha not
  const Camera ds2(CameraModel::kDoubleSphere, some);
  EXPECT_EQ(ds2.params()[DoubleSphereModel::kXi], 0.2);
  EXPECT_EQ(ds2.params()[DoubleSphereModel::kAlpha], 0.5);
  const Camera kb4(CameraModel::kKb4, head);
  EXPECT_EQ(kb4.num_params(), Kb4Model::kNumParams);
  EXPECT_TRUE((kb4.params().tail<4>().array() == 0.0).all());
}

TEST(CameraApiTest, FromParametersMatchesFromStructs) {
  const Camera a = test_camera();
  const Camera b(CameraModel::kPinholeRadtan, a.params(), a.image_width(), a.image_height());
  EXPECT_EQ(a.params(), b.params());
  EXPECT_EQ(b.intrinsics().fx, 536.07);
  EXPECT_EQ(b.distortion().k3, 0.252);
}

TEST(CameraApiTest, RoundTripsInsideTheImage) {
  const Camera camera = test_camera();
  const std::vector<Eigen::Vector3d> points = test_points();
  const Outputs out = run(camera, points);
  ASSERT_TRUE(out.all_ok);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_GE(out.pixels[i].x(), 0.0);
    EXPECT_LE(out.pixels[i].x(), 639.0);
    EXPECT_GE(out.pixels[i].y(), 0.0);
    EXPECT_LE(out.pixels[i].y(), 479.0);
    EXPECT_NEAR((out.bearings[i] - points[i].normalized()).norm(), 0.0, 1e-12) << i;
    EXPECT_NEAR(out.bearings[i].norm(), 1.0, 1e-15);
    Eigen::Vector2d distorted;
    ASSERT_TRUE(camera.distort_pixel(out.undistorted[i], &distorted));
    EXPECT_NEAR(distorted.x(), out.pixels[i].x(), 1e-8);
    EXPECT_NEAR(distorted.y(), out.pixels[i].y(), 1e-8);
  }
}

TEST(CameraApiTest, ConcurrentCallsGiveIdenticalResults) {
  const Camera camera = test_camera();
  const std::vector<Eigen::Vector3d> points = test_points();
  const Outputs reference = run(camera, points);
  ASSERT_TRUE(reference.all_ok);

  constexpr int kThreads = 8;
  constexpr int kRepetitions = 50;
  std::vector<Outputs> results(kThreads);
  std::atomic<int> ready{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      // Start together so that the calls overlap.
      ready.fetch_add(1);
      while (ready.load() < kThreads) std::this_thread::yield();
      for (int r = 0; r < kRepetitions; ++r) results[t] = run(camera, points);  // one shared camera
    });
  }
  for (std::thread& thread : threads) thread.join();

  for (int t = 0; t < kThreads; ++t) {
    ASSERT_TRUE(results[t].all_ok) << "thread " << t;
    for (std::size_t i = 0; i < points.size(); ++i) {
      // Bit-identical: no shared state, no order dependence.
      ASSERT_EQ(results[t].pixels[i], reference.pixels[i]) << "thread " << t << " point " << i;
      ASSERT_EQ(results[t].J_point[i], reference.J_point[i]);
      ASSERT_EQ(results[t].J_params[i], reference.J_params[i]);
      ASSERT_EQ(results[t].bearings[i], reference.bearings[i]);
      ASSERT_EQ(results[t].undistorted[i], reference.undistorted[i]);
    }
  }
}

TEST(CameraApiTest, AllocationCounterSeesAllocations) {
  // The check below means something only if the counter counts.
  static void* volatile sink = nullptr;
  AllocationCounter counter;
  sink = ::operator new(16);
  ::operator delete(sink);
  std::vector<double>* volatile heap_vector = new std::vector<double>(100);
  delete heap_vector;
  EXPECT_GE(counter.count(), 3);
}

TEST(CameraApiTest, ProjectUnprojectAndUndistortNeverAllocate) {
  const Camera camera = test_camera();
  const std::vector<Eigen::Vector3d> points = test_points();
  double checksum = 0.0;
  int failures = 0;           // calls that should succeed and did not
  int expected_failures = 0;  // calls that should fail and did
  long allocations = 0;
  {
    AllocationCounter counter;
    for (int repetition = 0; repetition < 100; ++repetition) {
      for (const Eigen::Vector3d& p : points) {
        const Camera copy = camera;  // copying does not allocate either
        Eigen::Vector2d pixel, undistorted, xy;
        Eigen::Vector3d bearing;
        Eigen::Matrix<double, 2, 3> J_point;
        ParamJacobian J_params;
        failures += !copy.project(p, &pixel);
        failures += !copy.project(p, &pixel, &J_point);
        failures += !copy.project(p, &pixel, &J_point, &J_params);
        failures += !copy.unproject(pixel, &bearing);
        failures += !copy.pixel_to_normalised(pixel, &xy);
        failures += !copy.undistort_pixel(pixel, &undistorted);
        Eigen::Vector2d distorted;
        failures += !copy.distort_pixel(undistorted, &distorted);
        const Eigen::Matrix3d K = copy.K();
        checksum += pixel.sum() + J_point.sum() + J_params.sum() + bearing.sum() + xy.sum() +
                    undistorted.sum() + distorted.sum() + K.sum();
      }
      // Failure paths must not allocate either (a message string would).
      Eigen::Vector2d pixel;
      Eigen::Vector3d bearing;
      expected_failures += !camera.project(Eigen::Vector3d(0.0, 0.0, -1.0), &pixel);
      expected_failures += !camera.unproject(Eigen::Vector2d(NAN, 0.0), &bearing);
    }
    allocations = counter.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(failures, 0);
  EXPECT_EQ(expected_failures, 200);
  EXPECT_TRUE(std::isfinite(checksum));
}

}  // namespace
}  // namespace camcalib
