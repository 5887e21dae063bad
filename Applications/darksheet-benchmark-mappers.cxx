// darksheet-benchmark-mappers: DarkSheet's GPU mapper against VTK's unstructured-grid volume
// mappers on self-intersecting phase-space meshes (issue 3). A benchmark, not a test: it
// prints one markdown table and asserts nothing (Utilities/benchmark-mappers.sh builds it
// and runs it under xvfb-run when DISPLAY is unset).
//
//   darksheet-benchmark-mappers [--grids 32,64] [--size 512] [--frames 5] [--timeout 120]
//                               [--setup-timeout 600]
//                               [--mappers ours,ours-cpu,cpu,pt,bunyk,resample]
//                               [--ks 4,8,16,32] [--resample 128] [--interactive-rate 4]
//                               [--cpu-threads 2]
//
// For each n of --grids a vtkZeldovichSource mesh (n^3 particles, z = 1, box 100000 kpc/h,
// seed 42) is rendered at size x size with one oblique perspective camera and one volume
// property (vtkPhaseSpaceReferenceRenderer::SetupDefaultTransferFunctions with the mesh's
// MeanDensity and spacing box/n) by
//   - vtkPhaseSpaceVolumeMapper at K = 4, 8, 16, 32, 64 grid slices, TF on log10(Density);
//   - ("ours-interactive", only when asked for) the same mapper's interactive frames, with
//     the render window's DesiredUpdateRate at --interactive-rate after the still warm-up
//     frame: its defaults and automatic coarsening, timed after --frames frames to settle;
//   - ("ours-cpu") the same mapper with Engine = CPU exact (the exact CPU renderer on
//     vtkSMPTools' threads, composited into VTK's framebuffer); the transfer function is
//     touched before each frame so that it does not reuse its cached image;
//   - ("cpu") the exact CPU engine: darksheet::RenderReferenceExact on --cpu-threads threads
//     (the renderer the mapper's CPU engine runs), timed like the mappers, with the ray/tet
//     events of a frame per second per core, over wall time and over process CPU time;
//   - vtkProjectedTetrahedraMapper (the factory gives vtkOpenGLProjectedTetrahedraMapper),
//   - vtkUnstructuredGridVolumeRayCastMapper (Bunyk ray casting, homogeneous integrator),
//   - ParaView's "Resample To Image" route: vtkResampleToImage to 128^3 (probing the cell
//     array, which gives point data: the value of one cell containing each sample) and
//     vtkSmartVolumeMapper (GPU ray casting);
// the three VTK mappers get a cell array Log10Density = log10(Density), since they apply
// the TF to the raw scalar. Every image is compared with the exact reference
// (vtkPhaseSpaceReferenceRenderer, same camera, size and TF): PSNR over 8-bit RGB over black.
//
// Timing: one warm-up frame (it includes uploads, sorting structures, the resampling is
// timed separately as setup), then --frames frames each timed as vtkRenderWindow::Render()
// + WaitForCompletion() (glFinish) with nothing changed. VTK keeps no still-frame cache:
// every Render() re-runs every mapper (projected tets re-sort and re-draw, Bunyk re-casts
// all rays, the GPU ray caster re-casts, ours re-runs all passes), which the frame times
// themselves show. Each mapper runs in its own child process, killed when one frame
// takes longer than --timeout seconds or setup longer than --setup-timeout.
//
// On llvmpipe (128 MiB GL_MAX_SHADER_STORAGE_BLOCK_SIZE) our mapper's 64-slice overflow
// grid fits at most about 418 x 418 pixels; at 512 it reports that error in its row.
// The column-density error of our mapper is not measured: its ColumnDensity mode draws
// colour-mapped 8-bit values, and the engine's float image is not exposed by the mapper.
#include "Core/Common/Error.h"
#include "Core/Render/LaneMath.h"
#include "Core/Render/ReferenceRenderer.h"
#include "SpawnSelf.h"
#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkPhaseSpaceCoreBridge.h"
#include "vtkPhaseSpaceReferenceRenderer.h"
#include "vtkPhaseSpaceVolumeMapper.h"
#include "vtkPointData.h"
#include "vtkProjectedTetrahedraMapper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkResampleToImage.h"
#include "vtkSMPTools.h"
#include "vtkSmartVolumeMapper.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnstructuredGrid.h"
#include "vtkUnstructuredGridVolumeRayCastMapper.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkWindowToImageFilter.h"
#include "vtkZeldovichSource.h"

#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace
{

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b)
{
  return std::chrono::duration<double>(b - a).count();
}

/// CPU time of this process (all threads), user + system.
double ProcessCPUSeconds()
{
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + 1e-6 * usage.ru_utime.tv_usec + usage.ru_stime.tv_sec +
    1e-6 * usage.ru_stime.tv_usec;
}

struct Options
{
  std::vector<int> Grids{ 32, 64 };
  std::vector<int> Ks{ 4, 8, 16, 32 };
  std::vector<std::string> Mappers{ "ours", "ours-cpu", "cpu", "pt", "bunyk", "resample" };
  int Size = 512;
  int Frames = 5;
  int Resample = 128;
  double Timeout = 120.0;
  double SetupTimeout = 600.0;
  double InteractiveRate = 4.0; ///< ours-interactive: the render window's DesiredUpdateRate
  int CPUThreads = 2;           ///< cpu: the exact CPU engine's threads
  // child mode
  std::string Child; // mapper name
  int Grid = 0;
  int K = 16;
  std::string Reference;
};

std::vector<std::string> SplitList(const std::string& s)
{
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
  {
    if (!item.empty())
    {
      out.push_back(item);
    }
  }
  return out;
}

std::vector<int> SplitInts(const std::string& s)
{
  std::vector<int> out;
  for (const std::string& item : SplitList(s))
  {
    out.push_back(std::atoi(item.c_str()));
  }
  return out;
}

double Field(vtkDataObject* data, const char* name)
{
  auto* a = vtkDataArray::SafeDownCast(data->GetFieldData()->GetAbstractArray(name));
  return a ? a->GetComponent(0, 0) : std::nan("");
}

vtkSmartPointer<vtkUnstructuredGrid> MakeMesh(int n)
{
  vtkNew<vtkZeldovichSource> source;
  source->SetGridSize(n);
  source->SetBoxSize(100000.0);
  source->SetRedshift(1.0);
  source->SetSeed(42);
  source->Update();
  vtkSmartPointer<vtkUnstructuredGrid> mesh =
    vtkUnstructuredGrid::SafeDownCast(source->GetOutput());
  return mesh;
}

// TestPhaseSpaceVolumeMapper's SetObliqueCamera, perspective, turn 0.4.
void SetObliqueCamera(vtkCamera* camera, double box)
{
  const double c = 0.5 * box;
  const double turn = 0.4;
  camera->SetFocalPoint(c, c, c);
  camera->SetPosition(
    c + 2.1 * box * std::cos(turn), c + 1.3 * box * std::sin(turn), c + 1.1 * box);
  camera->SetViewUp(0.0, 0.0, 1.0);
  camera->SetViewAngle(30.0);
  camera->SetParallelProjection(0);
}

void SetupProperty(vtkVolumeProperty* property, vtkUnstructuredGrid* mesh, int n)
{
  vtkPhaseSpaceReferenceRenderer::SetupDefaultTransferFunctions(
    property, Field(mesh, "MeanDensity"), Field(mesh, "BoxSize") / n);
}

double PSNR(const unsigned char* a, const unsigned char* b, std::size_t pixels)
{
  double squared = 0.0;
  for (std::size_t i = 0; i < 3 * pixels; ++i)
  {
    const double d = double(a[i]) - double(b[i]);
    squared += d * d;
  }
  const double mse = squared / (3.0 * pixels);
  return mse > 0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : 99.0;
}

// ---------------------------------------------------------------------------------------
// Child: one mapper on one mesh. Prints "READY setup_s", "FRAME s" per frame and
// "RESULT psnr" (or "ERROR text") on stdout, flushing each line.
void Say(const std::string& line)
{
  std::fputs((line + "\n").c_str(), stdout);
  std::fflush(stdout);
}

/// 8-bit RGB over black of a premultiplied float image, as the reference file stores it.
std::vector<unsigned char> ToRGB8(const std::vector<glm::vec4>& rgba)
{
  std::vector<unsigned char> rgb(3 * rgba.size());
  for (std::size_t p = 0; p < rgba.size(); ++p)
  {
    for (int c = 0; c < 3; ++c)
    {
      rgb[3 * p + c] = static_cast<unsigned char>(
        std::lround(255.0 * std::min(1.0, std::max(0.0, static_cast<double>(rgba[p][c])))));
    }
  }
  return rgb;
}

/// Child "cpu": the exact CPU engine (darksheet::RenderReferenceExact, the renderer the
/// mapper's CPU engine runs) on the same mesh, camera and TF, --cpu-threads threads.
/// Besides the frames it prints "EVENTS events cpu_seconds" of the last frame.
int RunCPUChild(const Options& o)
{
  try
  {
    vtkSmartPointer<vtkUnstructuredGrid> mesh = MakeMesh(o.Grid);
    const auto setupStart = Clock::now();
    vtkNew<vtkVolumeProperty> property;
    SetupProperty(property, mesh, o.Grid);
    vtkNew<vtkCamera> vtkCam;
    SetObliqueCamera(vtkCam, Field(mesh, "BoxSize"));
    std::vector<float> pointCopy;
    const darksheet::TetMeshView view =
      vtkPhaseSpaceCoreBridge::ViewTetMesh(mesh, "Density", pointCopy);
    const darksheet::TransferFunction tf =
      vtkPhaseSpaceCoreBridge::ConvertTransferFunction(property, darksheet::ScalarScale::Log10);
    const darksheet::Camera camera = vtkPhaseSpaceCoreBridge::ConvertCamera(vtkCam, 1.0);
    darksheet::ReferenceRenderSettings settings;
    settings.Width = o.Size;
    settings.Height = o.Size;
    settings.NumberOfThreads = o.CPUThreads;
    Say("READY " + std::to_string(Seconds(setupStart, Clock::now())));
    darksheet::ReferenceImage image;
    double cpuSeconds = 0.0;
    auto frame = [&]()
    {
      const double cpu0 = ProcessCPUSeconds();
      const auto t0 = Clock::now();
      image = darksheet::RenderReferenceExact(view, camera, tf, settings);
      const double seconds = Seconds(t0, Clock::now());
      cpuSeconds = ProcessCPUSeconds() - cpu0;
      return seconds;
    };
    Say("FIRST " + std::to_string(frame()));
    for (int f = 0; f < o.Frames; ++f)
    {
      Say("FRAME " + std::to_string(frame()));
    }
    Say("EVENTS " + std::to_string(image.Events) + " " + std::to_string(cpuSeconds));

    std::vector<unsigned char> reference(static_cast<std::size_t>(3) * o.Size * o.Size);
    std::ifstream in(o.Reference, std::ios::binary);
    in.read(
      reinterpret_cast<char*>(reference.data()), static_cast<std::streamsize>(reference.size()));
    const std::vector<unsigned char> rgb = ToRGB8(image.ToImage().RGBA);
    if (!in || rgb.size() != reference.size())
    {
      Say("ERROR cannot compare with the reference image");
      return 1;
    }
    Say("RESULT " +
      std::to_string(
        PSNR(rgb.data(), reference.data(), static_cast<std::size_t>(o.Size) * o.Size)));
  }
  catch (const darksheet::Error& e)
  {
    Say(std::string("ERROR ") + e.what());
    return 1;
  }
  return 0;
}

int RunChild(const Options& o)
{
  if (o.Child == "cpu")
  {
    return RunCPUChild(o);
  }
  const int n = o.Grid;
  vtkSmartPointer<vtkUnstructuredGrid> mesh = MakeMesh(n);
  const double box = Field(mesh, "BoxSize");

  vtkNew<vtkRenderWindow> window;
  window->SetSize(o.Size, o.Size);
  window->SetMultiSamples(0);
  window->OffScreenRenderingOn();
  vtkNew<vtkRenderer> renderer;
  renderer->SetBackground(0.0, 0.0, 0.0);
  window->AddRenderer(renderer);
  vtkNew<vtkVolumeProperty> property;
  SetupProperty(property, mesh, n);
  vtkNew<vtkVolume> volume;
  volume->SetProperty(property);

  // The VTK mappers see log10(Density) as their raw scalar.
  auto logMesh = vtkSmartPointer<vtkUnstructuredGrid>::New();
  const bool interactive = o.Child == "ours-interactive";
  const bool cpuEngine = o.Child == "ours-cpu";
  if (o.Child != "ours" && !interactive && !cpuEngine)
  {
    logMesh->ShallowCopy(mesh);
    vtkDataArray* density = mesh->GetCellData()->GetArray("Density");
    if (!density)
    {
      Say("ERROR no cell array Density");
      return 1;
    }
    vtkNew<vtkFloatArray> logDensity;
    logDensity->SetName("Log10Density");
    logDensity->SetNumberOfTuples(density->GetNumberOfTuples());
    for (vtkIdType i = 0; i < density->GetNumberOfTuples(); ++i)
    {
      const double rho = density->GetComponent(i, 0);
      logDensity->SetValue(i, rho > 0 ? static_cast<float>(std::log10(rho)) : -30.0f);
    }
    logMesh->GetCellData()->AddArray(logDensity);
    logMesh->GetCellData()->SetActiveScalars("Log10Density");
  }

  const auto setupStart = Clock::now();
  vtkSmartPointer<vtkPhaseSpaceVolumeMapper> ours;
  vtkSmartPointer<vtkAbstractVolumeMapper> mapper;
  vtkSmartPointer<vtkImageData> resampled;
  if (o.Child == "ours" || interactive || cpuEngine)
  {
    ours = vtkSmartPointer<vtkPhaseSpaceVolumeMapper>::New();
    ours->SetInputData(mesh);
    ours->SetK(o.K);
    ours->SetGridSlices(64);
    if (cpuEngine)
    {
      ours->SetEngineToCPUExact();
    }
    else
    {
      ours->SetEngineToGPU(); // Automatic would take the CPU engine on llvmpipe
      ours->ReuseRayPassesOff(); // every timed frame runs every pass
    }
    mapper = ours;
  }
  else if (o.Child == "pt")
  {
    auto pt = vtkSmartPointer<vtkProjectedTetrahedraMapper>::New();
    pt->SetInputData(logMesh);
    pt->SetScalarModeToUseCellFieldData();
    pt->SelectScalarArray("Log10Density");
    mapper = pt;
  }
  else if (o.Child == "bunyk")
  {
    auto rc = vtkSmartPointer<vtkUnstructuredGridVolumeRayCastMapper>::New();
    rc->SetInputData(logMesh);
    rc->SetScalarModeToUseCellFieldData();
    rc->SelectScalarArray("Log10Density");
    rc->AutoAdjustSampleDistancesOff();
    rc->SetImageSampleDistance(1.0f);
    mapper = rc;
  }
  else if (o.Child == "resample")
  {
    vtkNew<vtkResampleToImage> resample;
    resample->SetInputDataObject(logMesh);
    resample->UseInputBoundsOn();
    resample->SetSamplingDimensions(o.Resample, o.Resample, o.Resample);
    resample->Update();
    resampled = resample->GetOutput();
    resampled->GetPointData()->SetActiveScalars("Log10Density");
    auto smart = vtkSmartPointer<vtkSmartVolumeMapper>::New();
    smart->SetInputData(resampled);
    smart->SetRequestedRenderModeToGPU();
    smart->SetScalarModeToUsePointFieldData();
    smart->SelectScalarArray("Log10Density");
    smart->InteractiveAdjustSampleDistancesOff();
    smart->AutoAdjustSampleDistancesOff();
    double spacing[3];
    resampled->GetSpacing(spacing);
    smart->SetSampleDistance(
      static_cast<float>(0.5 * std::min({ spacing[0], spacing[1], spacing[2] })));
    mapper = smart;
  }
  else
  {
    Say("ERROR unknown mapper " + o.Child);
    return 1;
  }
  volume->SetMapper(mapper);
  renderer->AddVolume(volume);
  SetObliqueCamera(renderer->GetActiveCamera(), box);
  renderer->ResetCameraClippingRange();
  Say("READY " + std::to_string(Seconds(setupStart, Clock::now())));

  auto frame = [&]()
  {
    if (cpuEngine)
    {
      // The CPU engine reuses its image when nothing changed; a touched transfer function
      // makes every timed frame a full render, as VTK's own mappers do.
      property->Modified();
    }
    const auto t0 = Clock::now();
    window->Render();
    window->WaitForCompletion();
    return Seconds(t0, Clock::now());
  };
  // Warm-up frame (GL context, shader compilation, uploads, sort structures).
  const double first = frame();
  if (ours && std::strlen(ours->GetLastError()) > 0)
  {
    Say(std::string("ERROR ") + ours->GetLastError());
    return 1;
  }
  Say("FIRST " + std::to_string(first));
  if (interactive)
  {
    // What a ParaView user gets while dragging after the still render of the loaded data:
    // the mapper's interactive defaults, its automatic coarsening aiming at
    // 1 / DesiredUpdateRate seconds per frame. It adapts to the GPU times of the previous
    // frames: let it settle before the timed frames.
    window->SetDesiredUpdateRate(o.InteractiveRate);
    for (int f = 0; f < o.Frames; ++f)
    {
      Say("SETTLE " + std::to_string(frame()));
    }
  }
  for (int f = 0; f < o.Frames; ++f)
  {
    Say("FRAME " + std::to_string(frame()));
  }
  if (cpuEngine)
  {
    // The CPU engine hands its work to vtkSMPTools only when that backend is parallel;
    // with the Sequential one (Debian's default) it runs the renderer's own threads.
    const bool sequential = std::string(vtkSMPTools::GetBackend()) == "Sequential";
    Say(std::string("NOTE engine in use: ") + ours->GetEngineInUse() + ", " +
      (sequential ? "vtkSMPTools Sequential, so the renderer's own " +
            std::to_string(std::max(1u, std::thread::hardware_concurrency())) + " threads"
                  : std::string("vtkSMPTools ") + vtkSMPTools::GetBackend() + ", " +
            std::to_string(vtkSMPTools::GetEstimatedNumberOfThreads()) + " threads"));
  }
  if (interactive)
  {
    std::ostringstream note;
    note << "settled at reduction " << ours->GetLastImageReduction() << ", LOD "
         << ours->GetLastLodPixelError() << " px (" << o.Frames << " frames to settle)";
    Say("NOTE " + note.str());
  }

  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkImageData* image = grab->GetOutput();
  std::vector<unsigned char> reference(static_cast<std::size_t>(3) * o.Size * o.Size);
  std::ifstream in(o.Reference, std::ios::binary);
  in.read(
    reinterpret_cast<char*>(reference.data()), static_cast<std::streamsize>(reference.size()));
  if (!in || image->GetNumberOfPoints() != static_cast<vtkIdType>(o.Size) * o.Size)
  {
    Say("ERROR cannot compare with the reference image");
    return 1;
  }
  const double psnr = PSNR(static_cast<unsigned char*>(image->GetScalarPointer()), reference.data(),
    static_cast<std::size_t>(o.Size) * o.Size);
  std::string gl;
  if (auto* ogl = vtkOpenGLRenderWindow::SafeDownCast(window))
  {
    std::stringstream caps(ogl->ReportCapabilities());
    std::string line;
    while (std::getline(caps, line))
    {
      if (line.find("renderer string") != std::string::npos)
      {
        gl = line.substr(line.find(':') + 1);
        while (!gl.empty() && gl.front() == ' ')
        {
          gl.erase(gl.begin());
        }
      }
    }
  }
  Say("GL " + gl);
  Say("RESULT " + std::to_string(psnr));
  return 0;
}

// ---------------------------------------------------------------------------------------
// Parent.
struct Row
{
  std::string Mesh, Mapper, Note;
  double Setup = std::nan(""), First = std::nan(""), Median = std::nan(""), PSNR = std::nan("");
  int Frames = 0;
  std::string GL;
  double Events = std::nan("");     ///< cpu: events of one frame
  double CPUSeconds = std::nan(""); ///< cpu: process CPU time of that frame
  int Threads = 0;                  ///< cpu: threads it ran on
};

Row RunInChild(const std::vector<std::string>& arguments, const Options& o)
{
  Row row;
  const SpawnedChild child = SpawnSelf(arguments);
  if (child.Pid < 0)
  {
    row.Note = child.Error;
    return row;
  }
  const pid_t pid = child.Pid;
  const int readFd = child.StdoutFd;
  std::vector<double> frames;
  std::string pending;
  bool ready = false, done = false, killed = false;
  auto deadline = Clock::now() +
    std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.SetupTimeout));
  while (true)
  {
    const double left = Seconds(Clock::now(), deadline);
    if (left <= 0)
    {
      kill(pid, SIGKILL);
      killed = true;
      break;
    }
    pollfd p{ readFd, POLLIN, 0 };
    const int r = poll(&p, 1, static_cast<int>(std::min(left, 1e6) * 1000) + 1);
    if (r < 0)
    {
      continue;
    }
    if (r == 0)
    {
      continue; // the deadline check above kills it
    }
    char buffer[4096];
    const ssize_t got = read(readFd, buffer, sizeof buffer);
    if (got <= 0)
    {
      break; // child closed stdout (exited)
    }
    pending.append(buffer, static_cast<std::size_t>(got));
    std::size_t eol;
    while ((eol = pending.find('\n')) != std::string::npos)
    {
      const std::string line = pending.substr(0, eol);
      pending.erase(0, eol + 1);
      std::fprintf(stderr, "    %s\n", line.c_str());
      const std::string word = line.substr(0, line.find(' '));
      const std::string rest = line.size() > word.size() ? line.substr(word.size() + 1) : "";
      if (word == "READY")
      {
        ready = true;
        row.Setup = std::atof(rest.c_str());
      }
      else if (word == "FIRST")
      {
        row.First = std::atof(rest.c_str());
      }
      else if (word == "FRAME")
      {
        frames.push_back(std::atof(rest.c_str()));
      }
      else if (word == "GL")
      {
        row.GL = rest;
      }
      else if (word == "RESULT")
      {
        row.PSNR = std::atof(rest.c_str());
        done = true;
      }
      else if (word == "EVENTS")
      {
        std::istringstream values(rest);
        values >> row.Events >> row.CPUSeconds;
      }
      else if (word == "ERROR" || word == "NOTE")
      {
        row.Note = rest;
      }
      if (word == "READY" || word == "FIRST" || word == "FRAME" || word == "SETTLE")
      {
        // After setup, each frame (the warm-up one included) has --timeout seconds; the
        // final read-back re-renders once more.
        deadline = Clock::now() +
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.Timeout));
      }
    }
  }
  close(readFd);
  int status = 0;
  waitpid(pid, &status, 0);
  row.Frames = static_cast<int>(frames.size());
  if (!frames.empty())
  {
    std::sort(frames.begin(), frames.end());
    const std::size_t m = frames.size();
    row.Median = m % 2 ? frames[m / 2] : 0.5 * (frames[m / 2 - 1] + frames[m / 2]);
  }
  if (killed)
  {
    row.Note = ready ? "timeout: a frame took > " + std::to_string(int(o.Timeout)) + " s"
                     : "timeout: setup took > " + std::to_string(int(o.SetupTimeout)) + " s";
  }
  else if (!done && row.Note.empty())
  {
    if (WIFSIGNALED(status))
    {
      row.Note = std::string("crashed (") + strsignal(WTERMSIG(status)) + ")";
    }
    else
    {
      row.Note = "failed (exit " + std::to_string(WEXITSTATUS(status)) + ")";
    }
  }
  return row;
}

std::string CPUName()
{
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
  {
    if (line.rfind("model name", 0) == 0)
    {
      return line.substr(line.find(':') + 2);
    }
  }
  return "unknown CPU";
}

std::string Fixed(double v, int digits)
{
  if (std::isnan(v))
  {
    return "–";
  }
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

std::string Time(double v)
{
  return std::isnan(v) ? "–" : Fixed(v, v < 1.0 ? 3 : (v < 10 ? 2 : 1));
}

int RunParent(const Options& o, const std::string& self)
{
  (void)self;
  const auto start = Clock::now();
  std::vector<Row> rows;
  std::string gl;
  const std::string tmp = "/tmp/darksheet-benchmark-mappers-" + std::to_string(getpid());
  for (int n : o.Grids)
  {
    vtkSmartPointer<vtkUnstructuredGrid> mesh = MakeMesh(n);
    const std::string meshName =
      std::to_string(n) + "³ (" + Fixed(mesh->GetNumberOfCells() / 1e6, 2) + " M tets)";
    std::fprintf(stderr, "mesh %s: reference image %d x %d\n", meshName.c_str(), o.Size, o.Size);
    // The exact reference, same camera and TF (it ignores the clipping range).
    vtkNew<vtkCamera> camera;
    SetObliqueCamera(camera, Field(mesh, "BoxSize"));
    vtkNew<vtkVolumeProperty> property;
    SetupProperty(property, mesh, n);
    vtkNew<vtkPhaseSpaceReferenceRenderer> reference;
    reference->SetInputData(mesh);
    reference->SetCamera(camera);
    reference->SetVolumeProperty(property);
    reference->SetImageSize(o.Size, o.Size);
    const auto r0 = Clock::now();
    reference->Update();
    const double referenceSeconds = Seconds(r0, Clock::now());
    vtkDataArray* rgba = reference->GetOutput()->GetPointData()->GetArray("RGBA");
    std::vector<unsigned char> rgb(static_cast<std::size_t>(3) * rgba->GetNumberOfTuples());
    for (vtkIdType p = 0; p < rgba->GetNumberOfTuples(); ++p)
    {
      for (int c = 0; c < 3; ++c)
      {
        rgb[3 * p + c] = static_cast<unsigned char>(
          std::lround(255.0 * std::min(1.0, std::max(0.0, rgba->GetComponent(p, c)))));
      }
    }
    const std::string file = tmp + "-ref" + std::to_string(n) + ".rgb";
    std::ofstream(file, std::ios::binary)
      .write(reinterpret_cast<const char*>(rgb.data()), static_cast<std::streamsize>(rgb.size()));
    Row ref;
    ref.Mesh = meshName;
    ref.Mapper = "exact CPU reference (vtkPhaseSpaceReferenceRenderer, 2 threads)";
    ref.Median = referenceSeconds;
    ref.Frames = 1;
    ref.Note = "the oracle; one frame";
    rows.push_back(ref);

    std::vector<std::string> common{ "--child", "", "--grid", std::to_string(n), "--size",
      std::to_string(o.Size), "--frames", std::to_string(o.Frames), "--reference", file,
      "--resample", std::to_string(o.Resample) };
    for (const std::string& m : o.Mappers)
    {
      std::vector<int> ks = m == "ours" ? o.Ks : std::vector<int>{ 0 };
      for (int k : ks)
      {
        std::vector<std::string> args = common;
        args[1] = m;
        if (m == "ours")
        {
          args.push_back("--k");
          args.push_back(std::to_string(k));
        }
        std::string name;
        if (m == "ours")
        {
          name = "DarkSheet vtkPhaseSpaceVolumeMapper, Engine = GPU, K = " + std::to_string(k) +
            ", 64 slices";
        }
        else if (m == "ours-cpu")
        {
          name = "DarkSheet vtkPhaseSpaceVolumeMapper, Engine = CPU exact";
        }
        else if (m == "ours-interactive")
        {
          args.push_back("--interactive-rate");
          args.push_back(std::to_string(o.InteractiveRate));
          name = "DarkSheet vtkPhaseSpaceVolumeMapper, interactive frames (defaults, " +
            Fixed(1.0 / o.InteractiveRate, 2) + " s asked)";
        }
        else if (m == "cpu")
        {
          args.push_back("--cpu-threads");
          args.push_back(std::to_string(o.CPUThreads));
          name = "DarkSheet exact CPU engine (RenderReferenceExact, " +
            std::to_string(o.CPUThreads) + " threads)";
        }
        else if (m == "pt")
        {
          name = "vtkProjectedTetrahedraMapper (OpenGL)";
        }
        else if (m == "bunyk")
        {
          name = "vtkUnstructuredGridVolumeRayCastMapper (Bunyk, CPU)";
        }
        else
        {
          name = "vtkResampleToImage " + std::to_string(o.Resample) +
            "³ + vtkSmartVolumeMapper (GPU ray cast)";
        }
        std::fprintf(stderr, "  %s\n", name.c_str());
        Row row = RunInChild(args, o);
        row.Mesh = meshName;
        row.Mapper = name;
        if (m == "cpu" && !std::isnan(row.Events) && !std::isnan(row.Median))
        {
          // Events per second per core: over the median wall time on its threads (what a
          // user waits for, on a loaded machine pessimistic) and over the CPU time the
          // process really got (independent of other load).
          row.Note += (row.Note.empty() ? "" : "; ") + Fixed(row.Events / 1e6, 1) + " M events; " +
            Fixed(row.Events / (row.Median * o.CPUThreads) / 1e6, 2) +
            " M events/s per core (wall), " + Fixed(row.Events / row.CPUSeconds / 1e6, 2) +
            " M/s per CPU-second; expm1/log10/log1p " +
            (darksheet::LaneMathIsVectorized() ? "in libmvec lanes" : "scalar (no libmvec)");
        }
        if (!row.GL.empty())
        {
          gl = row.GL;
        }
        rows.push_back(row);
      }
    }
    std::remove(file.c_str());
  }

  std::printf("## Unstructured-grid volume mappers on phase-space meshes\n\n");
  std::printf("Machine: %s, %u hardware threads (nproc). OpenGL renderer: %s.\n\n",
    CPUName().c_str(), std::thread::hardware_concurrency(), gl.empty() ? "unknown" : gl.c_str());
  std::printf("Debian's ParaView/VTK is built -O0 (Debug): the VTK mappers' times are "
              "pessimistic; ours is built Release.\n\n");
  std::printf("Goal: at least 40 dB PSNR against the reference in no more than 1.0x the "
              "projected-tetrahedra time.\n\n");
  std::printf("Zel'dovich meshes, z = 1, box 100000 kpc/h, seed 42; %d x %d pixels, oblique "
              "perspective camera; default log-density TF. Times: median of %d still frames "
              "after one warm-up frame (Render() + glFinish). PSNR: 8-bit RGB over black "
              "against the exact reference.\n\n",
    o.Size, o.Size, o.Frames);
  std::printf("| mesh | mapper | setup s | warm-up frame s | median frame s | frames | "
              "PSNR dB | × PT time | note |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows)
  {
    double pt = std::nan("");
    for (const Row& q : rows)
    {
      if (q.Mesh == r.Mesh && q.Mapper.rfind("vtkProjectedTetrahedra", 0) == 0)
      {
        pt = q.Median;
      }
    }
    const bool isRef = r.Mapper.rfind("exact", 0) == 0;
    std::printf("| %s | %s | %s | %s | %s | %d | %s | %s | %s |\n", r.Mesh.c_str(),
      r.Mapper.c_str(), isRef ? "–" : Time(r.Setup).c_str(), isRef ? "–" : Time(r.First).c_str(),
      Time(r.Median).c_str(), r.Frames, isRef ? "(exact)" : Fixed(r.PSNR, 1).c_str(),
      isRef || std::isnan(pt) || std::isnan(r.Median) ? "–" : Fixed(r.Median / pt, 2).c_str(),
      r.Note.c_str());
  }
  std::printf("\nTotal wall time: %.0f s.\n", Seconds(start, Clock::now()));
  return 0;
}

} // namespace

int main(int argc, char* argv[])
{
  Options o;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto next = [&]() -> std::string
    {
      if (i + 1 >= argc)
      {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--grids")
      o.Grids = SplitInts(next());
    else if (a == "--ks")
      o.Ks = SplitInts(next());
    else if (a == "--mappers")
      o.Mappers = SplitList(next());
    else if (a == "--size")
      o.Size = std::atoi(next().c_str());
    else if (a == "--frames")
      o.Frames = std::max(1, std::atoi(next().c_str()));
    else if (a == "--resample")
      o.Resample = std::atoi(next().c_str());
    else if (a == "--timeout")
      o.Timeout = std::atof(next().c_str());
    else if (a == "--setup-timeout")
      o.SetupTimeout = std::atof(next().c_str());
    else if (a == "--child")
      o.Child = next();
    else if (a == "--grid")
      o.Grid = std::atoi(next().c_str());
    else if (a == "--k")
      o.K = std::atoi(next().c_str());
    else if (a == "--reference")
      o.Reference = next();
    else if (a == "--interactive-rate")
      o.InteractiveRate = std::atof(next().c_str());
    else if (a == "--cpu-threads")
      o.CPUThreads = std::max(1, std::atoi(next().c_str()));
    else
    {
      std::printf("usage: %s [--grids 32,64] [--size 512] [--frames 5] [--timeout 120]\n"
                  "  [--setup-timeout 600] [--mappers ours,ours-cpu,cpu,pt,bunyk,resample]\n"
                  "  [--ks 4,8,16,32]"
                  " [--resample 128] [--interactive-rate 4] [--cpu-threads 2]\n"
                  "  (mapper ours-cpu: the mapper with Engine = CPU exact)\n"
                  "  (mapper cpu: the exact CPU engine, RenderReferenceExact on --cpu-threads\n"
                  "   threads, with its events per second per core)\n"
                  "  (mapper ours-interactive: the mapper's interactive frames at the render\n"
                  "   window's DesiredUpdateRate --interactive-rate, timed after they settle)\n",
        argv[0]);
      return a == "--help" ? 0 : 2;
    }
  }
  return o.Child.empty() ? RunParent(o, argv[0]) : RunChild(o);
}
