#include "vtkPhaseSpaceStillFrames.h"

#include "vtkObjectFactory.h"

#include "StillFrameJob.h"

vtkStandardNewMacro(vtkPhaseSpaceStillFrames);

void vtkPhaseSpaceStillFrames::SetProgressive(bool progressive)
{
  darksheet::SetProgressiveStillFrames(progressive);
  darksheet::LogStillFrameEvent(
    progressive ? "progressive-on" : "progressive-off", darksheet::StillFrameKey());
}

bool vtkPhaseSpaceStillFrames::GetProgressive()
{
  return darksheet::GetProgressiveStillFrames();
}

int vtkPhaseSpaceStillFrames::GetNumberOfRunningFrames()
{
  return darksheet::GetStillFrameActivity().Running;
}

double vtkPhaseSpaceStillFrames::GetProgress()
{
  return darksheet::GetStillFrameActivity().Progress;
}

vtkTypeUInt64 vtkPhaseSpaceStillFrames::GetFinishedCount()
{
  return darksheet::GetStillFrameActivity().Finished;
}

void vtkPhaseSpaceStillFrames::CancelAll()
{
  darksheet::CancelAllStillFrames();
}

void vtkPhaseSpaceStillFrames::LogEvent(const char* event)
{
  darksheet::LogStillFrameEvent(event, darksheet::StillFrameKey());
}

void vtkPhaseSpaceStillFrames::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  const darksheet::StillFrameActivity activity = darksheet::GetStillFrameActivity();
  os << indent << "Progressive: " << darksheet::GetProgressiveStillFrames() << "\n";
  os << indent << "Running: " << activity.Running << " Progress: " << activity.Progress
     << " Finished: " << activity.Finished << "\n";
}
