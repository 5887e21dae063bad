#include "pqDarkSheetStillFrameProgress.h"

#include "pqApplicationCore.h"
#include "pqProgressManager.h"
#include "pqServerManagerModel.h"
#include "pqView.h"
#include "vtkPhaseSpaceStillFrames.h"

#include <QString>

#include <cmath>

namespace
{
// Often enough that a finished frame shows within a blink, rarely enough to cost nothing.
constexpr int PollMilliSeconds = 100;
}

pqDarkSheetStillFrameProgress::pqDarkSheetStillFrameProgress(QObject* parent)
  : Superclass(parent)
{
  this->Timer.setInterval(PollMilliSeconds);
  QObject::connect(&this->Timer, &QTimer::timeout, this, &pqDarkSheetStillFrameProgress::poll);
}

pqDarkSheetStillFrameProgress::~pqDarkSheetStillFrameProgress() = default;

void pqDarkSheetStillFrameProgress::startup()
{
  vtkPhaseSpaceStillFrames::SetProgressive(true);
  this->LastFinishedCount = vtkPhaseSpaceStillFrames::GetFinishedCount();
  this->Timer.start();
}

void pqDarkSheetStillFrameProgress::shutdown()
{
  this->Timer.stop();
  vtkPhaseSpaceStillFrames::SetProgressive(false);
  vtkPhaseSpaceStillFrames::CancelAll();
  if (this->ShowingProgress)
  {
    this->endProgress();
  }
}

void pqDarkSheetStillFrameProgress::poll()
{
  pqApplicationCore* core = pqApplicationCore::instance();
  if (!core)
  {
    return;
  }
  const int running = vtkPhaseSpaceStillFrames::GetNumberOfRunningFrames();
  if (running > 0 && !this->ShowingProgress)
  {
    this->beginProgress();
  }
  if (this->ShowingProgress)
  {
    if (running > 0)
    {
      const int percent =
        static_cast<int>(std::floor(100.0 * vtkPhaseSpaceStillFrames::GetProgress()));
      core->getProgressManager()->setProgress(
        QString("DarkSheet: full-quality frame (%1 running)").arg(running), percent);
    }
    else
    {
      this->endProgress();
    }
  }
  const std::uint64_t finished = vtkPhaseSpaceStillFrames::GetFinishedCount();
  if (finished != this->LastFinishedCount)
  {
    this->LastFinishedCount = finished;
    this->renderViews();
  }
}

void pqDarkSheetStillFrameProgress::beginProgress()
{
  pqProgressManager* progress = pqApplicationCore::instance()->getProgressManager();
  // A locked manager ignores everyone but its locker (our enable would not count, and our
  // later disable would undo someone else's): try again at the next poll.
  if (progress->isLocked())
  {
    return;
  }
  // The frame is computed in the background: unlike a pipeline update, it must not eat
  // the user's mouse and key events while the bar shows.
  this->PreviouslyUnblocked = progress->unblockEvents(true);
  progress->setEnableProgress(true);
  progress->setEnableAbort(true);
  QObject::connect(
    progress, &pqProgressManager::abort, this, &pqDarkSheetStillFrameProgress::abortFrames);
  this->ShowingProgress = true;
  vtkPhaseSpaceStillFrames::LogEvent("progress-begin");
}

void pqDarkSheetStillFrameProgress::endProgress()
{
  pqApplicationCore* core = pqApplicationCore::instance();
  if (!core)
  {
    this->ShowingProgress = false;
    return;
  }
  pqProgressManager* progress = core->getProgressManager();
  if (progress->isLocked())
  {
    return; // as in beginProgress: at the next poll
  }
  QObject::disconnect(
    progress, &pqProgressManager::abort, this, &pqDarkSheetStillFrameProgress::abortFrames);
  progress->setProgress(QString("DarkSheet: full-quality frame"), 100);
  progress->setEnableAbort(false);
  progress->setEnableProgress(false);
  progress->unblockEvents(this->PreviouslyUnblocked);
  this->ShowingProgress = false;
  vtkPhaseSpaceStillFrames::LogEvent("progress-end");
}

void pqDarkSheetStillFrameProgress::abortFrames()
{
  // The coarse frames stay on screen; the cancelled frames are not restarted until their
  // view changes.
  vtkPhaseSpaceStillFrames::CancelAll();
}

void pqDarkSheetStillFrameProgress::renderViews()
{
  pqApplicationCore* core = pqApplicationCore::instance();
  if (!core || !core->getServerManagerModel())
  {
    return;
  }
  // Views whose frame is not finished draw their coarse frame again (cached, cheap); the
  // one whose frame finished shows it.
  for (pqView* view : core->getServerManagerModel()->findItems<pqView*>())
  {
    view->render();
  }
  vtkPhaseSpaceStillFrames::LogEvent("views-rendered");
}
