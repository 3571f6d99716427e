// The terrain background of `hcc plot`: the hillshade formula against values computed by
// hand for planes, the rendered image of a plane, and a whole `run_plot` over a DEM file
// whose pixels are read back from the PNG.
#include "cli/terrain_image.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli/plot_command.h"

namespace hcc::cli {
namespace {

const double kRoot2 = std::sqrt(2.0);

// With A = 315 deg, h = 45 deg the sun direction is (-1/2, 1/2, 1/sqrt 2), so
// shade(p, q) = (1/sqrt 2 + p/2 - q/2) / sqrt(1 + p^2 + q^2).
TEST(Hillshade, FlatGroundIsTheSineOfTheAltitude) {
  EXPECT_NEAR(hillshade(0, 0), 1 / kRoot2, 1e-15);
  EXPECT_NEAR(hillshade(0, 0, 0, 30), 0.5, 1e-15);
  EXPECT_NEAR(hillshade(0, 0, 123, 90), 1.0, 1e-15);
}

TEST(Hillshade, PlanesOfKnownGradient) {
  // normal (-p, -q, 1)/|.| = (-1/2, 1/2, 1/sqrt 2): facing the sun
  EXPECT_NEAR(hillshade(1 / kRoot2, -1 / kRoot2), 1.0, 1e-15);
  // z = x: (1/sqrt 2 + 1/2) / sqrt 2 = 1/2 + 1/(2 sqrt 2)
  EXPECT_NEAR(hillshade(1, 0), 0.5 + 1 / (2 * kRoot2), 1e-15);
  // z = y (rising to the north, towards the sun's side): (1/sqrt 2 - 1/2) / sqrt 2
  EXPECT_NEAR(hillshade(0, 1), 0.5 - 1 / (2 * kRoot2), 1e-15);
  // z = -sqrt 2 x: the normal is perpendicular to the sun, and steeper is in shadow
  EXPECT_NEAR(hillshade(-kRoot2, 0), 0.0, 1e-15);
  EXPECT_EQ(hillshade(-3, 0), 0.0);
  // the sun due east (A = 90) at 45 deg on z = -x (facing east, 45 deg): full light
  EXPECT_NEAR(hillshade(-1, 0, 90, 45), 1.0, 1e-15);
}

uint32_t pixel(cairo_surface_t* s, int i, int j) {
  const unsigned char* d = cairo_image_surface_get_data(s);
  return reinterpret_cast<const uint32_t*>(d + j * cairo_image_surface_get_stride(s))[i];
}

TEST(RenderTerrain, HillshadeOfAPlaneIsOneGrey) {
  const auto t = stdlib::Terrain::plane(3.0, 1.0, 0.0);
  TerrainImageInfo info;
  cairo_surface_t* s = render_terrain(t, Shade::kHillshade, {-5, 5, 0, 2, 20, 4}, &info);
  const uint32_t v = static_cast<uint32_t>(std::lround(255 * (0.5 + 1 / (2 * kRoot2))));  // 218
  EXPECT_EQ(v, 218u);
  for (int j = 0; j < 4; ++j) {
    for (int i = 0; i < 20; ++i) EXPECT_EQ(pixel(s, i, j), 0xff000000u | v << 16 | v << 8 | v);
  }
  EXPECT_EQ(info.inside, 80);
  cairo_surface_destroy(s);
}

TEST(RenderTerrain, HeightRampAndTransparentOffTheMap) {
  // the grid z = x on nodes x = 0..4, y = 0..1: bilinear and bicubic are exact for it
  std::vector<double> z;
  for (int j = 0; j < 2; ++j) {
    for (int i = 0; i < 5; ++i) z.push_back(i);
  }
  const stdlib::Terrain t(stdlib::Grid(5, 2, 0, 0, 1, 1, z));
  TerrainImageInfo info;
  // 6 pixels of 1 m from x = -1 to 5: centres -0.5 (off), 0.5 .. 3.5, 4.5 (off)
  cairo_surface_t* s = render_terrain(t, Shade::kHeight, {-1, 5, 0, 1, 6, 1}, &info);
  EXPECT_EQ(info.inside, 4);
  EXPECT_NEAR(info.z_lo, 0.5, 1e-12);
  EXPECT_NEAR(info.z_hi, 3.5, 1e-12);
  EXPECT_EQ(pixel(s, 0, 0), 0u);
  EXPECT_EQ(pixel(s, 5, 0), 0u);
  const uint32_t want[] = {0, 85, 170, 255};  // (x - 0.5) / 3 of 255
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(pixel(s, i + 1, 0), 0xff000000u | want[i] << 16 | want[i] << 8 | want[i]) << i;
  }
  cairo_surface_destroy(s);
}

TEST(GeneratorSpec, SeedOrKeys) {
  stdlib::GeneratorParams p;
  stdlib::Interpolation how;
  std::string why;
  ASSERT_TRUE(parse_generator_spec("7", &p, &how, &why)) << why;
  EXPECT_EQ(p.seed, 7u);
  EXPECT_EQ(how, stdlib::Interpolation::kBicubic);
  ASSERT_TRUE(
      parse_generator_spec("seed=3,size=40,cell=0.5,craters=15,rocks=80,"
                           "interpolation=bilinear",
                           &p, &how, &why))
      << why;
  EXPECT_EQ(p.seed, 3u);
  EXPECT_EQ(p.size, 40.0);
  EXPECT_EQ(p.cell, 0.5);
  EXPECT_EQ(p.crater_count, 15);
  EXPECT_EQ(p.rock_count, 80);
  EXPECT_EQ(how, stdlib::Interpolation::kBilinear);
  for (const char* bad : {"", "x", "-1", "1.5", "seed=1,", "depth=2", "7,size=3", "size=abc",
                          "interpolation=cubic", "craters=1e9"}) {
    EXPECT_FALSE(parse_generator_spec(bad, &p, &how, &why)) << bad;
    EXPECT_NE(why.find("--terrain-generator"), std::string::npos) << bad;
  }
}

class PlotOverDem : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() /
        ("hcc_plot_terrain_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    // the plane z = 0.5 x + 0.2 y on nodes every 1 m over [0, 10] x [0, 10]
    std::ofstream dem(dir_ / "plane.asc");
    dem << "ncols 11\nnrows 11\nxllcenter 0\nyllcenter 0\ncellsize 1\n";
    for (int r = 0; r < 11; ++r) {  // rows run north to south in an ESRI grid
      for (int i = 0; i < 11; ++i) dem << 0.5 * i + 0.2 * (10 - r) << ' ';
      dem << '\n';
    }
    std::ofstream csv(dir_ / "route.csv");
    csv << "time,x,y\n0,1,1\n1,9,1\n2,9,9\n";
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  PlotOptions options() const {
    PlotOptions o;
    o.files = {(dir_ / "route.csv").string()};
    o.xs = {"x"};
    o.ys = {"y"};
    o.png_out = (dir_ / "out.png").string();
    o.terrain_file = (dir_ / "plane.asc").string();
    return o;
  }
  std::filesystem::path dir_;
};

TEST_F(PlotOverDem, PixelsAreTheHillshadeOfThePlane) {
  std::ostringstream err;
  ASSERT_EQ(run_plot(options(), err), 0) << err.str();
  EXPECT_EQ(err.str(), "");
  cairo_surface_t* s = cairo_image_surface_create_from_png((dir_ / "out.png").c_str());
  ASSERT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
  ASSERT_EQ(cairo_image_surface_get_width(s), 800);
  ASSERT_EQ(cairo_image_surface_get_height(s), 600);
  // (1/sqrt 2 + 0.5/2 - 0.2/2) / sqrt(1 + 0.25 + 0.04), by the formula worked by hand
  const double shade = (1 / kRoot2 + 0.25 - 0.1) / std::sqrt(1.29);
  const auto v = static_cast<uint32_t>(std::lround(255 * shade));
  // the plot area is x 70 .. 780, y 20 .. 545; away from the legend, the line and the frame
  for (auto [i, j] : {std::pair{425, 282}, std::pair{300, 400}, std::pair{600, 200}}) {
    EXPECT_EQ(pixel(s, i, j) & 0xffffffu, v << 16 | v << 8 | v) << i << "," << j;
  }
  EXPECT_EQ(pixel(s, 10, 10) & 0xffffffu, 0xffffffu);  // the margin stays white
  cairo_surface_destroy(s);
}

TEST_F(PlotOverDem, HeightMapIsOrientedAndScaled) {
  PlotOptions o = options();
  o.shade = "height";
  std::ostringstream err;
  ASSERT_EQ(run_plot(o, err), 0) << err.str();
  cairo_surface_t* s = cairo_image_surface_create_from_png((dir_ / "out.png").c_str());
  ASSERT_EQ(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
  // The extent is the series' [1, 9] padded by 5%: [0.6, 9.4] on both axes, over the
  // 710 x 525 pixels from (70, 20). z = 0.5 x + 0.2 y spans 0.7 * 0.6 .. 0.7 * 9.4 (to the
  // half pixel, 0.01 m, which the tolerance of 2 grey levels covers).
  for (auto [i, j] : {std::pair{425, 282}, std::pair{300, 400}, std::pair{600, 200},
                      std::pair{120, 500}, std::pair{740, 60}}) {
    const double x = 0.6 + (i - 70 + 0.5) * 8.8 / 710, y = 9.4 - (j - 20 + 0.5) * 8.8 / 525;
    const double want = 255 * (0.5 * x + 0.2 * y - 0.42) / (0.7 * 8.8);
    const double got = pixel(s, i, j) & 0xff;
    EXPECT_NEAR(got, want, 2.0) << i << "," << j;
  }
  cairo_surface_destroy(s);
}

TEST_F(PlotOverDem, BadTerrainInput) {
  std::ostringstream err;
  PlotOptions o = options();
  o.terrain_file = (dir_ / "missing.asc").string();
  EXPECT_EQ(run_plot(o, err), 66);
  EXPECT_NE(err.str().find("cannot read the terrain"), std::string::npos) << err.str();
  EXPECT_FALSE(std::filesystem::exists(dir_ / "out.png"));

  std::ofstream(dir_ / "junk.asc") << "not a raster\n";
  o.terrain_file = (dir_ / "junk.asc").string();
  err.str("");
  EXPECT_EQ(run_plot(o, err), 65);
  EXPECT_NE(err.str().find("is not a usable DEM"), std::string::npos) << err.str();

  o = options();
  o.shade = "relief";
  err.str("");
  EXPECT_EQ(run_plot(o, err), 64);
  o.shade = "";
  o.terrain_generator = "7";
  err.str("");
  EXPECT_EQ(run_plot(o, err), 64);  // both a file and the generator
  o.terrain_file.clear();
  o.terrain_generator = "size=-1";
  err.str("");
  EXPECT_EQ(run_plot(o, err), 64);
  EXPECT_NE(err.str().find("size"), std::string::npos) << err.str();
}

TEST_F(PlotOverDem, ASeriesOffTheMapIsANote) {
  std::ofstream(dir_ / "route.csv") << "time,x,y\n0,1,1\n1,12,1\n";
  std::ostringstream err;
  ASSERT_EQ(run_plot(options(), err), 0) << err.str();
  EXPECT_NE(err.str().find("note: 1 of 2 points of the series 'y' are outside the terrain's map"),
            std::string::npos)
      << err.str();
}

}  // namespace
}  // namespace hcc::cli
