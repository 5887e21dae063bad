/**
 * @class   pqDarkSheetStillFrameProgress
 * @brief   The ParaView GUI's side of DarkSheet's progressive still frames.
 *
 * Started with the plugin in the Qt client (an auto-start interface; pvpython and pvbatch
 * never create it). It turns progressive still frames on (vtkPhaseSpaceStillFrames), so
 * that a still render of a Phase Space Volume representation shows a coarse frame at once
 * instead of freezing the GUI for the full-quality frame, which is computed in the
 * background. It then polls: while full-quality frames are computed it drives ParaView's
 * progress bar (whose Abort button cancels them) without blocking the GUI, and when one
 * finishes it asks the views to render, which shows it.
 */
#ifndef pqDarkSheetStillFrameProgress_h
#define pqDarkSheetStillFrameProgress_h

#include <QObject>
#include <QTimer>

#include <cstdint>

class pqDarkSheetStillFrameProgress : public QObject
{
  Q_OBJECT
  typedef QObject Superclass;

public:
  pqDarkSheetStillFrameProgress(QObject* parent = nullptr);
  ~pqDarkSheetStillFrameProgress() override;

  void startup();
  void shutdown();

private Q_SLOTS:
  void poll();
  void abortFrames();

private:
  Q_DISABLE_COPY(pqDarkSheetStillFrameProgress)

  void beginProgress();
  void endProgress();
  void renderViews();

  QTimer Timer;
  bool ShowingProgress = false;
  bool PreviouslyUnblocked = false;
  std::uint64_t LastFinishedCount = 0;
};

#endif
