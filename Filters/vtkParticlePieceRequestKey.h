/**
 * @class   vtkParticlePieceRequestKey
 * @brief   The pipeline request by which a consumer says a Lagrangian particle piece suffices.
 *
 * The key behind vtkPhaseSpaceMeshBuilder::PARTICLE_PIECE_SUFFICES(), what lets the reader
 * and the Zel'dovich source with BuildMesh Automatic build the tets only when a consumer
 * needs cells. Values in a port's pipeline information: 1, the port's consumers accept the
 * particle piece (the Phase Space Volume representation, the column density mass map and the
 * reference renderer also take tets); 0, they need cells. The source reads the value that
 * reaches its output when it executes. Per request pass:
 *
 * - A DarkSheet consumer sets 1 on its input in RequestUpdateExtent.
 * - Any other filter (Threshold, a Python filter, Fetch's reduction filter) asks for cells:
 *   when its request passes upstream the key writes 0 on its input, whatever its own
 *   consumers asked, since it may need the cells itself. ParaView's vtkPVPostFilter, which
 *   sits behind every source proxy's port and only passes data on, forwards the value as
 *   it is; ParaView's selection extraction (vtkPVExtractSelection), which every display
 *   keeps on the port and updates with every render, writes nothing. (The key is put on every output port during REQUEST_INFORMATION so that each
 *   filter's request passes through it.)
 * - Only a request for cells over an Automatic particle piece makes the source execute
 *   again; a request for the particle piece over tets does not (the consumer takes the
 *   tets), so a particle consumer and a cell consumer of the same output do not make the
 *   source alternate. The data object records what the source made (DataKey, see
 *   vtkPhaseSpaceMeshBuilder::AUTOMATIC_MESH_KIND()); pass-through filters copy the record.
 *
 * The key never asks anything of a source that does not record AUTOMATIC_MESH_KIND.
 */
#ifndef vtkParticlePieceRequestKey_h
#define vtkParticlePieceRequestKey_h

#include "DarkSheetFiltersModule.h" // for export macro
#include "vtkInformationIntegerRequestKey.h"

class vtkAlgorithm;

class DARKSHEETFILTERS_EXPORT vtkParticlePieceRequestKey : public vtkInformationIntegerRequestKey
{
public:
  vtkTypeMacro(vtkParticlePieceRequestKey, vtkInformationIntegerRequestKey);

  /// `dataKey` is the data-object key in which a source records what it made.
  vtkParticlePieceRequestKey(const char* name, const char* location, vtkInformationIntegerKey* dataKey);
  ~vtkParticlePieceRequestKey() override = default;

  /// A request for cells (0) over a particle piece made on Automatic.
  bool NeedToExecute(vtkInformation* pipelineInfo, vtkInformation* dobjInfo) override;

  /// Sources record what they made themselves; a pass-through filter's output gets its
  /// input's record, any other filter's output none.
  void StoreMetaData(
    vtkInformation* request, vtkInformation* pipelineInfo, vtkInformation* dobjInfo) override;

  /// Upstream (REQUEST_UPDATE_EXTENT): through vtkPVPostFilter the value as it is, through
  /// any other filter 0. Downstream (REQUEST_INFORMATION): the key onto the outputs.
  void CopyDefaultInformation(
    vtkInformation* request, vtkInformation* fromInfo, vtkInformation* toInfo) override;

  /// The algorithm producing the port whose pipeline information `info` is (or null).
  static vtkAlgorithm* ProducerOf(vtkInformation* info);
  /// Whether `algorithm` only passes its input on (ParaView's vtkPVPostFilter).
  static bool PassesThrough(vtkAlgorithm* algorithm);
  /// Whether `algorithm`'s request says nothing about cells (ParaView's display selection
  /// extraction, vtkPVExtractSelection, which updates with every render).
  static bool AsksNothing(vtkAlgorithm* algorithm);

private:
  vtkParticlePieceRequestKey(const vtkParticlePieceRequestKey&) = delete;
  void operator=(const vtkParticlePieceRequestKey&) = delete;
};

#endif
