// darksheet-egl-render: the GPU engine without X, VTK or ParaView, through an EGL context
// (Mesa's surfaceless platform here, the NVIDIA EGL device on GPU servers).
//
//   darksheet-egl-render [--snapshot FILE | --grid N --box KPC_H --seed S --redshift Z]
//                        [--output FILE.png] [--column-output FILE.f32] [--size W H]
//                        [--k K] [--slices S] [--preset cosmic-web] [--parallel]
//                        [--azimuth DEG] [--elevation DEG] [--distance BOXES]
//                        [--frames N] [--reference] [--repeat-check N]
//                        [--lod PIXELS] [--budget-mib MIB] [--calibrate-floor]
//
// --reference: also renders the exact CPU reference of the same view and prints PSNR,
// the fraction of pixels within 1/255 and the column-density mass error (a GPU check).
// --repeat-check N: renders the same frame N times and prints the largest difference
// between any of them and the first (race check: 0 means bit-identical).
// --model: with the reference, also the CPU model of what the GPU does beyond the
// k-buffer (OverflowGridModel.h) on the reference's exact events: PSNR of the model against
// the reference and of the GPU against the model. With --frames 0 only the model runs
// (seconds instead of minutes on llvmpipe, to try a change to the grid's rules).
//
// --edit-transfer-function: after the timed frames (which run every pass), one frame with
// the transfer function's opacities halved, as an edit in ParaView's colour-map editor
// makes: the tile whose rays the last frame left runs the resolve alone
// (GPURenderSettings::ReuseRayPasses: the whole frame when it is one tile); its time and how
// many tiles did are printed.
//
// --calibrate-floor: every frame also runs the floor calibration (Engine/Passes/
// FloorCalibration.h) and the last frame's passes are printed in fragments per second beside
// the rates of a bare raster pass, a bare additive pass and a bare K-slot insertion over
// the same fragments.
//
// Renders emission-absorption to PNG (over black) and, with --column-output, the column
// density as raw little-endian float32, rows bottom to top, preceded by a 16-byte header
// "DSCD" uint32 width uint32 height float32 pixel-area (0 for perspective). Progress on
// stderr; bad input or a missing GL feature: a message and exit code 1 (2 for usage).
#include "Core/Common/Error.h"
#include "Core/ICs/ZeldovichGenerator.h"
#include "Core/IO/SnapshotIO.h"
#include "Core/Mesh/LagrangianGrid.h"
#include "Core/Mesh/PhaseSpaceMesh.h"
#include "Core/Render/Camera.h"
#include "Core/Render/ImageCompare.h"
#include "Core/Render/OverflowGridModel.h"
#include "Core/Render/ReferenceRenderer.h"
#include "Core/Render/TransferFunctionPresets.h"
#include "HeadlessEGLContext.h"
#include "HostFramebuffer.h"
#include "PhaseSpaceGLEngine.h"

#include <png.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

namespace
{

struct Options
{
  std::string Snapshot;
  std::string Output = "darksheet-egl.png";
  std::string ColumnOutput;
  int Width = 768;
  int Height = 768;
  int Grid = 64;
  double Box = 100000.0;
  int Seed = 42;
  double Redshift = 1.0;
  int K = 16;
  int Slices = 64;
  std::string Preset = "cosmic-web";
  bool Parallel = false;
  double Azimuth = 33.0;
  double Elevation = 27.0;
  double Distance = 2.3;
  int Frames = 1;
  bool Reference = false;
  double Lod = 0.0;
  int BudgetMiB = 512;
  int RepeatCheck = 0;
  int Reduction = 0; ///< 0: RenderToImage; >= 1: Render() into a framebuffer (interactive path)
  bool GeometryShader = false; ///< build the tets in the geometry shader, not the set-up pre-pass
  bool DepthRejection = true;  ///< GPURenderSettings::DepthTestRejection
  bool RecordSplit = true;     ///< GPURenderSettings::SplitRecordsBetweenDraws
  bool RegisterList = true;    ///< GPURenderSettings::RegisterList
  /// GPURenderSettings::DepthRange
  darksheet::DepthRangePath DepthRange = darksheet::DepthRangePath::Automatic;
  bool TileCulling = true;     ///< GPURenderSettings::CullFullResolutionPerTile
  bool Model = false;          ///< with --reference: also the CPU model of the overflow grid
  bool CalibrateFloor = false; ///< the floor calibration beside the passes' rates
  bool EditTransferFunction = false; ///< time a transfer-function edit after the frames
};

[[noreturn]] void Usage(const std::string& message)
{
  std::cerr << "darksheet-egl-render: " << message << "\n"
            << "usage: darksheet-egl-render [--snapshot FILE | --grid N --box KPC_H --seed S "
               "--redshift Z]\n"
               "       [--output FILE.png] [--column-output FILE.f32] [--size W H] [--k K]\n"
               "       [--slices S] [--preset cosmic-web|column] [--parallel]\n"
               "       [--azimuth DEG] [--elevation DEG] [--distance BOXES] [--frames N]\n"
               "       [--reference] [--repeat-check N] [--lod PIXELS] [--budget-mib MIB]\n"
               "       [--reduction R]   (R >= 1: time the on-screen path, Render() into a\n"
               "                          framebuffer at 1/R resolution, as interactive frames)\n"
               "       [--geometry-shader]  (build the tets in the geometry shader instead of\n"
               "                             the set-up compute pre-pass, for comparison)\n"
               "       [--no-depth-rejection]  (one k-buffer draw: no tet is sent past the\n"
               "                                list by the depth test, for comparison)\n"
               "       [--no-record-split]  (both k-buffer draws draw every set-up record;\n"
               "                             the same image, for comparison)\n"
               "       [--no-register-list]  (the k-buffer's first draw shifts the list in\n"
               "                              the buffer for every K; the same image)\n"
               "       [--depth-range auto|walk|raster]  (the depth-range pass walks the\n"
               "                                set-up records in compute or rasterises\n"
               "                                them; auto: walk on a software rasterizer;\n"
               "                                the same image either way)\n"
               "       [--no-tile-culling]  (every tile draws every cell of a Lagrangian\n"
               "                             grid, in the grid's order, for comparison)\n"
               "       [--model]  (with the reference, the CPU model of the overflow grid too:\n"
               "                   model vs reference and GPU vs model; --frames 0 skips the\n"
               "                   GPU frames, to measure the model alone)\n"
               "       [--calibrate-floor]  (the passes' fragments/s beside a bare raster,\n"
               "                             additive and K-slot insertion pass of the same\n"
               "                             fragments)\n"
               "       [--edit-transfer-function]  (time one frame after a colour-map edit,\n"
               "                                    which may run the resolve alone)\n";
  std::exit(2);
}

Options Parse(int argc, char* argv[])
{
  Options o;
  auto next = [&](int& i) -> std::string
  {
    if (i + 1 >= argc)
    {
      Usage(std::string(argv[i]) + " needs a value");
    }
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--snapshot")
      o.Snapshot = next(i);
    else if (a == "--output")
      o.Output = next(i);
    else if (a == "--column-output")
      o.ColumnOutput = next(i);
    else if (a == "--size")
    {
      o.Width = std::stoi(next(i));
      o.Height = std::stoi(next(i));
    }
    else if (a == "--grid")
      o.Grid = std::stoi(next(i));
    else if (a == "--box")
      o.Box = std::stod(next(i));
    else if (a == "--seed")
      o.Seed = std::stoi(next(i));
    else if (a == "--redshift")
      o.Redshift = std::stod(next(i));
    else if (a == "--k")
      o.K = std::stoi(next(i));
    else if (a == "--slices")
      o.Slices = std::stoi(next(i));
    else if (a == "--preset")
      o.Preset = next(i);
    else if (a == "--parallel")
      o.Parallel = true;
    else if (a == "--azimuth")
      o.Azimuth = std::stod(next(i));
    else if (a == "--elevation")
      o.Elevation = std::stod(next(i));
    else if (a == "--distance")
      o.Distance = std::stod(next(i));
    else if (a == "--frames")
      o.Frames = std::stoi(next(i));
    else if (a == "--reference")
      o.Reference = true;
    else if (a == "--lod")
      o.Lod = std::stod(next(i));
    else if (a == "--budget-mib")
      o.BudgetMiB = std::stoi(next(i));
    else if (a == "--repeat-check")
      o.RepeatCheck = std::stoi(next(i));
    else if (a == "--reduction")
      o.Reduction = std::stoi(next(i));
    else if (a == "--geometry-shader")
      o.GeometryShader = true;
    else if (a == "--no-depth-rejection")
      o.DepthRejection = false;
    else if (a == "--no-record-split")
      o.RecordSplit = false;
    else if (a == "--no-register-list")
      o.RegisterList = false;
    else if (a == "--depth-range")
    {
      const std::string path = next(i);
      if (path != "auto" && path != "walk" && path != "raster")
      {
        Usage("--depth-range takes auto, walk or raster, not " + path);
      }
      o.DepthRange = path == "walk" ? darksheet::DepthRangePath::Walk
        : path == "raster"          ? darksheet::DepthRangePath::Raster
                                    : darksheet::DepthRangePath::Automatic;
    }
    else if (a == "--no-tile-culling")
      o.TileCulling = false;
    else if (a == "--calibrate-floor")
      o.CalibrateFloor = true;
    else if (a == "--edit-transfer-function")
      o.EditTransferFunction = true;
    else if (a == "--model")
    {
      o.Model = true;
      o.Reference = true;
    }
    else if (a == "--help" || a == "-h")
      Usage("GPU rendering through EGL, no display needed");
    else
      Usage("unknown option " + a);
  }
  if (o.Width <= 0 || o.Height <= 0 || o.Grid < 2 || o.K < 1 || o.Slices < 1 || o.Frames < 0 ||
    (o.Frames == 0 && !o.Model) || o.Reduction < 0)
  {
    Usage("sizes, grid, k, slices and frames must be positive (grid at least 2; frames 0 only "
          "with --model)");
  }
  return o;
}

/// The on-screen path (what the VTK mapper runs): Render() into a W x H float framebuffer
/// cleared to transparent black, read back as the image's premultiplied RGBA.
bool RenderOnScreen(darksheet::HostFramebuffer& target, darksheet::PhaseSpaceGLEngine& engine,
  const darksheet::GPURenderSettings& settings, darksheet::Image& image, std::string& error)
{
  const float clear[4] = { 0, 0, 0, 0 };
  target.BindAndClear(clear);
  const bool ok = engine.Render(settings, error);
  image.Width = target.Width();
  image.Height = target.Height();
  image.RGBA = target.Read();
  image.ColumnDensity.assign(image.RGBA.size(), 0.0f);
  return ok;
}

bool WritePNG(const std::string& file, const darksheet::Image& image)
{
  FILE* fp = std::fopen(file.c_str(), "wb");
  if (!fp)
  {
    std::cerr << "darksheet-egl-render: cannot write " << file << "\n";
    return false;
  }
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png)))
  {
    png_destroy_write_struct(&png, &info);
    std::fclose(fp);
    std::cerr << "darksheet-egl-render: libpng failed writing " << file << "\n";
    return false;
  }
  png_init_io(png, fp);
  png_set_IHDR(png, info, image.Width, image.Height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
    PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  std::vector<unsigned char> row(3 * static_cast<std::size_t>(image.Width));
  for (int y = image.Height - 1; y >= 0; --y) // PNG rows go top to bottom
  {
    for (int x = 0; x < image.Width; ++x)
    {
      const glm::vec4& c = image.RGBA[static_cast<std::size_t>(y) * image.Width + x];
      for (int ch = 0; ch < 3; ++ch)
      {
        row[3 * x + ch] =
          static_cast<unsigned char>(std::lround(255.0 * std::clamp(c[ch], 0.0f, 1.0f)));
      }
    }
    png_write_row(png, row.data());
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(fp);
  return true;
}

bool WriteColumn(const std::string& file, const darksheet::Image& image, float pixelArea)
{
  std::ofstream out(file, std::ios::binary);
  const std::uint32_t header[3] = { 0x44434453u /* "DSCD" */,
    static_cast<std::uint32_t>(image.Width), static_cast<std::uint32_t>(image.Height) };
  out.write(reinterpret_cast<const char*>(header), sizeof(header));
  out.write(reinterpret_cast<const char*>(&pixelArea), sizeof(pixelArea));
  out.write(reinterpret_cast<const char*>(image.ColumnDensity.data()),
    static_cast<std::streamsize>(sizeof(float) * image.ColumnDensity.size()));
  if (!out)
  {
    std::cerr << "darksheet-egl-render: cannot write " << file << "\n";
    return false;
  }
  return true;
}

// 8-bit RGB error of `gpu` against `cpu` (both premultiplied over black).
void PrintImageError(const darksheet::Image& gpu, const darksheet::Image& cpu)
{
  const darksheet::ColorAgreement e = darksheet::CompareColors(gpu, cpu);
  std::printf(
    "reference check: PSNR %.1f dB, %.4f of pixels within 1/255\n", e.PSNR, e.FractionWithin1Of255);
}

double Seconds(std::chrono::steady_clock::time_point since)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

/// Each pass's and floor pass's fastest time over the frames (the machine may be shared:
/// the minimum is the least disturbed).
struct FastestPasses
{
  darksheet::GPUFrameStats Stats;
  void Keep(const darksheet::GPUFrameStats& frame, bool first)
  {
    if (first)
    {
      this->Stats = frame;
      return;
    }
    for (int pass = 0; pass < 3; ++pass)
    {
      this->Stats.PassMilliSeconds[pass] =
        std::min(this->Stats.PassMilliSeconds[pass], frame.PassMilliSeconds[pass]);
      this->Stats.FloorMilliSeconds[pass] =
        std::min(this->Stats.FloorMilliSeconds[pass], frame.FloorMilliSeconds[pass]);
    }
    this->Stats.MilliSeconds = std::min(this->Stats.MilliSeconds, frame.MilliSeconds);
    this->Stats.SetUpMilliSeconds =
      std::min(this->Stats.SetUpMilliSeconds, frame.SetUpMilliSeconds);
    this->Stats.FloorWalkMilliSeconds =
      std::min(this->Stats.FloorWalkMilliSeconds, frame.FloorWalkMilliSeconds);
  }
};

/// The passes' and the floor passes' fragments per second (millions), the fastest of
/// `frames` frames each.
void PrintFloorTable(const darksheet::GPUFrameStats& stats, int frames)
{
  const double hits = static_cast<double>(stats.FragmentsTotal);
  const auto rate = [hits](double ms) { return ms > 0.0 ? hits / (1e3 * ms) : 0.0; };
  std::printf("floor calibration: %zu chords (fragments that hit their tet), %zu coverage "
              "fragments; the additive floor counted %zu hits%s\n",
    stats.FragmentsTotal, stats.FloorRasterFragments, stats.FloorHitFragments,
    stats.FloorHitFragments == stats.FragmentsTotal ? " (the same)" : " (DIFFERENT: a bug)");
  std::printf(
    "  %-34s %10s %14s   (fastest of %d frame(s))\n", "pass", "GPU ms", "M chords/s", frames);
  const struct
  {
    const char* Name;
    double MilliSeconds;
  } rows[] = { { "depth range (+ set-up, slab ends)", stats.PassMilliSeconds[0] },
    { "k-buffer", stats.PassMilliSeconds[1] },
    { "floor: raster (atomic per fragment)", stats.FloorMilliSeconds[0] },
    { "floor: additive (chord + atomic)", stats.FloorMilliSeconds[1] },
    { "floor: K-slot insertion (lock free)", stats.FloorMilliSeconds[2] },
    { "floor: compute walk (chord + atomic)", stats.FloorWalkMilliSeconds } };
  for (const auto& row : rows)
  {
    std::printf("  %-34s %10.1f %14.2f\n", row.Name, row.MilliSeconds, rate(row.MilliSeconds));
  }
  std::printf("  frame (GPU time stamps; with several tiles the sum of their passes) %.1f ms; "
              "the wall-clock median below includes the calibration\n",
    stats.MilliSeconds);
  std::printf("  set-up pre-pass alone %.1f ms per run (in the depth-range pass always; in every "
              "pass when the tile needs several set-up batches)\n",
    stats.SetUpMilliSeconds);
  std::printf("  compute walk: no rasteriser, the rows of each record's polygon walked by a "
              "compute invocation; it counted %zu hits%s\n",
    stats.FloorWalkHits,
    stats.FloorWalkHits == stats.FragmentsTotal ? " (the same)" : " (DIFFERENT: a bug)");
  std::printf("  (raster floor in coverage fragments: %.2f M/s; resolve %.1f ms)\n",
    stats.FloorMilliSeconds[0] > 0.0
      ? static_cast<double>(stats.FloorRasterFragments) / (1e3 * stats.FloorMilliSeconds[0])
      : 0.0,
    stats.PassMilliSeconds[2]);
}

/// One frame after halving the transfer function's opacities, with ReuseRayPasses on (a
/// colour-map edit); prints its time and whether it ran the resolve alone.
template <typename Render>
bool TimeTransferFunctionEdit(darksheet::PhaseSpaceGLEngine& engine,
  darksheet::GPURenderSettings& settings, darksheet::TransferFunction tf, Render&& render,
  std::string& error)
{
  for (float& opacity : tf.Opacities)
  {
    opacity *= 0.5f;
  }
  engine.SetTransferFunction(tf);
  settings.ReuseRayPasses = true;
  darksheet::Image edited;
  const auto start = std::chrono::steady_clock::now();
  const bool ok = render(edited);
  const double seconds = Seconds(start);
  settings.ReuseRayPasses = false;
  if (!ok)
  {
    std::cerr << "darksheet-egl-render: the transfer-function edit failed: " << error << "\n";
    return false;
  }
  const darksheet::GPUFrameStats& stats = engine.GetLastFrameStats();
  std::printf("transfer-function edit: %.1f ms, %d of %d tile(s) by the resolve alone\n",
    1000.0 * seconds, stats.TilesResolvedAlone, stats.Tiles);
  return true;
}

/// Prints the frames' median time and the last frame's passes, and writes the PNG.
bool ReportFrames(const Options& options, const darksheet::GPURenderSettings& settings,
  const darksheet::PhaseSpaceGLEngine& engine, std::vector<double> frameSeconds,
  const darksheet::Image& image)
{
  std::sort(frameSeconds.begin(), frameSeconds.end());
  const darksheet::GPUFrameStats& stats = engine.GetLastFrameStats();
  std::cerr << "darksheet-egl-render: " << options.Frames << " frame(s) at " << options.Width << "x"
            << options.Height << ", K = " << options.K << ", LOD " << options.Lod << " px, "
            << (options.Reduction > 0
                   ? "on-screen path, reduction " + std::to_string(options.Reduction) + ", "
                   : std::string())
            << (settings.SetUpPrePass && engine.GetCapabilities().SetUpPrePass
                   ? "set-up pre-pass, "
                   : "geometry shader, ")
            << stats.Tiles << " tile(s), " << stats.BytesAllocated / (1 << 20) << " MiB: median "
            << 1000.0 * frameSeconds[frameSeconds.size() / 2] << " ms\n";
  std::cerr << "darksheet-egl-render: last frame: GPU passes (ms) depth range "
            << stats.PassMilliSeconds[0] << ", k-buffer " << stats.PassMilliSeconds[1]
            << ", resolve " << stats.PassMilliSeconds[2] << "; tets drawn per level";
  for (std::size_t level = 0; level < stats.TetsDrawnPerLevel.size(); ++level)
  {
    std::cerr << " " << stats.TetsDrawnPerLevel[level];
  }
  std::cerr << "; fragments " << stats.FragmentsTotal << " (" << stats.ChordsThroughList
            << " through the k-buffer list, the rest past it by the depth test), max events "
               "per pixel "
            << stats.MaxEventsPerPixel << "; set-up batches run " << stats.SetUpBatchesRun
            << "; records in both k-buffer draws " << stats.RecordsPerDrawClass[0]
            << ", the first alone " << stats.RecordsPerDrawClass[1] << ", the second alone "
            << stats.RecordsPerDrawClass[2] << "; k-buffer list "
            << (stats.KBufferListSlots > 0
                   ? "in registers (" + std::to_string(stats.KBufferListSlots) + " slots)"
                   : std::string("shifted in the buffer"))
            << "; depth range " << (stats.DepthRangeWalked ? "walked in compute" : "rasterised")
            << "\n";
  if (!WritePNG(options.Output, image))
  {
    return false;
  }
  std::cout << "darksheet-egl-render: wrote " << options.Output << "\n";
  return true;
}

/// Renders the frame RepeatCheck more times and prints the largest difference from `first`.
bool RepeatCheck(const Options& options, const std::function<bool(darksheet::Image&)>& render,
  const darksheet::Image& first, const std::string& error)
{
  float worst = 0.0f;
  for (int r = 0; r < options.RepeatCheck; ++r)
  {
    darksheet::Image again;
    if (!render(again))
    {
      std::cerr << "darksheet-egl-render: rendering failed: " << error << "\n";
      return false;
    }
    for (std::size_t p = 0; p < again.RGBA.size(); ++p)
    {
      for (int c = 0; c < 4; ++c)
      {
        worst = std::max(worst, std::abs(again.RGBA[p][c] - first.RGBA[p][c]));
      }
    }
  }
  std::printf("repeat check: %d renders, largest difference from the first %.3g\n",
    options.RepeatCheck, worst);
  return true;
}

/// The exact CPU reference of the same view against the GPU's image (when there is one)
/// and, with --model, the CPU model of the overflow grid (OverflowGridModel.h) on the
/// reference's exact events, against both: how far the GPU is from the rules it follows,
/// and how far those rules are from the exact image.
bool CheckAgainstReference(const Options& options, const darksheet::ParticleSet& particles,
  const darksheet::LagrangianGrid& grid, const darksheet::Camera& camera,
  const darksheet::TransferFunction& tf, const darksheet::PhaseSpaceGLEngine& engine,
  const darksheet::Image* gpu)
{
  const darksheet::PhaseSpaceMesh mesh = darksheet::BuildPhaseSpaceMesh(particles, grid);
  darksheet::ReferenceRenderSettings reference;
  reference.Width = options.Width;
  reference.Height = options.Height;
  darksheet::Image model;
  try
  {
    if (options.Model)
    {
      model.RGBA.assign(static_cast<std::size_t>(options.Width) * options.Height, glm::vec4(0.0f));
      darksheet::OverflowGridSettings overflow;
      overflow.K = options.K;
      overflow.Slices = options.Slices;
      glm::dvec3 lo, hi;
      engine.GetMeshBounds(&lo.x, &hi.x);
      darksheet::BoxDepthRange(darksheet::CameraFrame::Make(camera, options.Width, options.Height),
        lo, hi, overflow.HistogramNear, overflow.HistogramFar);
      reference.PixelEvents = [&](
                                int px, int py, const std::vector<darksheet::DensityEvent>& events)
      {
        model.RGBA[static_cast<std::size_t>(py) * options.Width + px] =
          glm::vec4(darksheet::CompositeWithOverflowGrid(events, tf, overflow).RGBA);
      };
    }
    const darksheet::Image cpu = darksheet::RenderReference(mesh.View(), camera, tf, reference);
    if (gpu)
    {
      PrintImageError(*gpu, cpu);
    }
    if (options.Model)
    {
      const darksheet::ColorAgreement toReference = darksheet::CompareColors(model, cpu);
      std::printf("model check: the CPU model against the reference PSNR %.1f dB (%.4f of "
                  "pixels within 1/255)",
        toReference.PSNR, toReference.FractionWithin1Of255);
      if (gpu && (options.Lod > 0.0 || options.Reduction > 1))
      {
        // Coarser tets or fewer rays than the reference's: not the model's events.
        std::printf("; no GPU comparison (the model has no level of detail or reduction)");
      }
      else if (gpu)
      {
        const darksheet::ColorAgreement toGPU = darksheet::CompareColors(*gpu, model);
        std::printf("; the GPU against the model PSNR %.1f dB (%.4f within 1/255)", toGPU.PSNR,
          toGPU.FractionWithin1Of255);
      }
      std::printf("\n");
    }
  }
  catch (const darksheet::Error& e)
  {
    std::cerr << "darksheet-egl-render: reference failed: " << e.what() << "\n";
    return false;
  }
  return true;
}

} // namespace

int main(int argc, char* argv[])
{
  const Options options = Parse(argc, argv);
  auto start = std::chrono::steady_clock::now();
  darksheet::ParticleSet particles;
  try
  {
    if (options.Snapshot.empty())
    {
      darksheet::ZeldovichParameters p;
      p.GridSize = options.Grid;
      p.BoxSize = options.Box;
      p.Seed = static_cast<std::uint64_t>(options.Seed);
      p.ScaleFactor = 1.0 / (1.0 + options.Redshift);
      particles = darksheet::GenerateZeldovich(p);
    }
    else
    {
      particles = darksheet::ReadSnapshot(options.Snapshot);
    }
  }
  catch (const darksheet::Error& e)
  {
    std::cerr << "darksheet-egl-render: " << e.what() << "\n";
    return 1;
  }
  darksheet::LagrangianGrid grid;
  try
  {
    grid = darksheet::SortIntoLagrangianOrder(
      particles, { 0, 0, 0 }, options.Snapshot.empty() ? "Zel'dovich" : options.Snapshot);
  }
  catch (const darksheet::Error& e)
  {
    std::cerr << "darksheet-egl-render: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "darksheet-egl-render: " << particles.Size() << " particles ("
            << darksheet::TetsPerCell * particles.Size() << " tets) ready in " << Seconds(start)
            << " s\n";

  darksheet::HeadlessEGLContext context;
  std::string error;
  if (!context.Create(error))
  {
    std::cerr << "darksheet-egl-render: no EGL OpenGL context: " << error << "\n";
    return 1;
  }
  darksheet::PhaseSpaceGLEngine engine;
  if (!engine.Initialize(error))
  {
    std::cerr << "darksheet-egl-render: " << error << "\n";
    return 1;
  }
  const darksheet::GLCapabilities& caps = engine.GetCapabilities();
  std::cerr << "darksheet-egl-render: " << context.GetPlatformDescription() << ", " << caps.Renderer
            << ", GL " << caps.Version << ", k-buffer sync: " << caps.KBufferSynchronisation
            << "\n";

  const double box = particles.BoxSize[0];
  const double meanDensity = particles.ParticleMass * particles.Size() /
    (particles.BoxSize[0] * particles.BoxSize[1] * particles.BoxSize[2]);
  engine.SetLagrangianParticles(reinterpret_cast<const float*>(particles.Positions.data()),
    grid.Dims.data(), particles.BoxSize, particles.ParticleMass / darksheet::TetsPerCell);
  darksheet::TransferFunction tf;
  try
  {
    tf = darksheet::SampleTransferFunctionPreset(options.Preset, meanDensity, box / grid.Dims[0]);
    engine.SetTransferFunction(tf);
  }
  catch (const darksheet::Error& e)
  {
    std::cerr << "darksheet-egl-render: " << e.what() << "\n";
    return 1;
  }
  darksheet::Camera camera;
  const double az = options.Azimuth * M_PI / 180.0, el = options.Elevation * M_PI / 180.0;
  const glm::dvec3 centre(0.5 * box);
  camera.FocalPoint = centre;
  camera.Position = centre +
    options.Distance * box *
      glm::dvec3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  camera.ViewUp = glm::dvec3(0.0, 0.0, 1.0);
  camera.Parallel = options.Parallel;
  camera.ParallelScale = 0.75 * box;
  engine.SetCamera(camera);

  darksheet::GPURenderSettings settings;
  settings.Width = options.Width;
  settings.Height = options.Height;
  settings.K = options.K;
  settings.GridSlices = options.Slices;
  settings.LodPixelError = options.Lod;
  settings.MemoryBudgetBytes = static_cast<std::size_t>(std::max(options.BudgetMiB, 1)) << 20;
  settings.ImageReduction = std::max(options.Reduction, 1);
  settings.SetUpPrePass = !options.GeometryShader;
  settings.DepthTestRejection = options.DepthRejection;
  settings.SplitRecordsBetweenDraws = options.RecordSplit;
  settings.RegisterList = options.RegisterList;
  settings.DepthRange = options.DepthRange;
  settings.CullFullResolutionPerTile = options.TileCulling;
  settings.CalibrateFloor = options.CalibrateFloor;
  // Timed frames and the repeat check run every pass (else a frame of one tile drawn again
  // would run the resolve alone).
  settings.ReuseRayPasses = false;
  if (options.CalibrateFloor && (options.Reduction > 0 || options.GeometryShader))
  {
    Usage("--calibrate-floor needs the offscreen path and the set-up pre-pass (no --reduction, "
          "no --geometry-shader)");
  }
  std::unique_ptr<darksheet::HostFramebuffer> onScreen;
  if (options.Reduction > 0)
  {
    onScreen = std::make_unique<darksheet::HostFramebuffer>(options.Width, options.Height);
  }
  auto render = [&](darksheet::Image& result)
  {
    if (onScreen)
    {
      return RenderOnScreen(*onScreen, engine, settings, result, error); // the read waits
    }
    return engine.RenderToImage(settings, result, error);
  };
  darksheet::Image image;
  std::vector<double> frameSeconds;
  FastestPasses fastest;
  for (int frame = 0; frame < options.Frames; ++frame)
  {
    start = std::chrono::steady_clock::now();
    if (!render(image))
    {
      std::cerr << "darksheet-egl-render: rendering failed: " << error << "\n";
      return 1;
    }
    frameSeconds.push_back(Seconds(start));
    if (options.CalibrateFloor)
    {
      fastest.Keep(engine.GetLastFrameStats(), frame == 0);
    }
  }
  if (options.CalibrateFloor)
  {
    PrintFloorTable(fastest.Stats, options.Frames);
  }
  if (options.Frames > 0 && !ReportFrames(options, settings, engine, frameSeconds, image))
  {
    return 1;
  }
  if (options.Frames > 0 && options.RepeatCheck > 0 && !RepeatCheck(options, render, image, error))
  {
    return 1;
  }
  if (options.Frames > 0 && options.EditTransferFunction &&
    !TimeTransferFunctionEdit(engine, settings, tf, render, error))
  {
    return 1;
  }
  if (options.Reference &&
    !CheckAgainstReference(
      options, particles, grid, camera, tf, engine, options.Frames > 0 ? &image : nullptr))
  {
    return 1;
  }
  if (options.Frames > 0 && !options.ColumnOutput.empty())
  {
    settings.Mode = darksheet::RenderMode::ColumnDensity;
    darksheet::Image column;
    if (!engine.RenderToImage(settings, column, error))
    {
      std::cerr << "darksheet-egl-render: column density failed: " << error << "\n";
      return 1;
    }
    const double pixel = options.Parallel ? 2.0 * camera.ParallelScale / options.Height : 0.0;
    if (!WriteColumn(options.ColumnOutput, column, static_cast<float>(pixel * pixel)))
    {
      return 1;
    }
    std::cout << "darksheet-egl-render: wrote " << options.ColumnOutput << "\n";
  }
  engine.ReleaseGraphicsResources();
  return 0;
}
