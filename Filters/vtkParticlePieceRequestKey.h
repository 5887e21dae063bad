/**
 * @class   vtkParticlePieceRequestKey
 * @brief   Pipeline key by which a port's consumers decide between particle piece and tets.
 *
 * The key behind vtkPhaseSpaceMeshBuilder::PARTICLE_PIECE_SUFFICES(), what lets the reader
 * and the Zel'dovich source on BuildMesh Automatic build the tets only while some consumer
 * needs cells. It is used in two places:
 *
 * - On a consumer's *input port information* (static, set in FillInputPortInformation): 1
 *   says the consumer takes a Lagrangian particle piece (DarkSheet's Phase Space Column
 *   Density and Phase Space Reference Render; they take tets too).
 * - On the *pipeline information* of every output port downstream of such a source (put
 *   there during REQUEST_INFORMATION), so that the executive asks NeedToExecute below
 *   before each update of that port.
 *
 * A port's consumers want cells when one of them, alive and still connected, is a filter
 * that has updated through the port at least once and is neither a DarkSheet consumer nor
 * ParaView's selection extraction (vtkPVExtractSelection, which every display keeps on the
 * port and updates with every render): Threshold, Calculator, a Python filter, Fetch's
 * reduction filter. (The port remembers them by weak reference when their update request
 * passes upstream through the key.) Through ParaView's vtkPVPostFilter, behind every
 * source proxy's port, its own consumers are asked. Displays have no outputs and ask for
 * nothing: the Phase Space Volume representation takes either kind; a Surface display of
 * a particle piece shows no cells; writers (no outputs either) write what is there. The
 * decision depends only on which filters are connected, so it is the same on every rank
 * and in every pass of one update, and a particle consumer and a cell consumer of the same
 * output do not make the source alternate; deleting the cell consumer brings the particle
 * piece back at the source's next update.
 *
 * A source on Automatic records what it made in its output's information (DataKey,
 * vtkPhaseSpaceMeshBuilder::AUTOMATIC_MESH_KIND()); a pass-through filter's output gets its
 * input's record. A port then needs to execute when what its consumers want differs from
 * what the record says. Outputs without a record (BuildMesh On or Off, other filters) never
 * execute because of this key.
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

  /// What the port's consumers want differs from what its data's record says.
  bool NeedToExecute(vtkInformation* pipelineInfo, vtkInformation* dobjInfo) override;

  /// Sources record what they made themselves; a pass-through filter's output gets its
  /// input's record, any other filter's output none.
  void StoreMetaData(
    vtkInformation* request, vtkInformation* pipelineInfo, vtkInformation* dobjInfo) override;

  /// Puts the key on the pipeline information of the ports downstream (REQUEST_INFORMATION);
  /// upstream (REQUEST_UPDATE_EXTENT) remembers the requesting filter on its input port.
  void CopyDefaultInformation(
    vtkInformation* request, vtkInformation* fromInfo, vtkInformation* toInfo) override;

  /// Whether some remembered consumer of the output port whose pipeline information is
  /// `outInfo` (through pass-through filters, at most 16 deep) needs cells.
  bool ConsumersWantCells(vtkInformation* outInfo, int depth = 0);

  /// The algorithm producing the port whose pipeline information `info` is (or null).
  static vtkAlgorithm* ProducerOf(vtkInformation* info);
  /// Whether `algorithm` only passes its input on (ParaView's vtkPVPostFilter).
  static bool PassesThrough(vtkAlgorithm* algorithm);
  /// Whether `algorithm` consuming a port wants nothing of it (ParaView's selection
  /// extraction).
  static bool WantsNothing(vtkAlgorithm* algorithm);

private:
  vtkParticlePieceRequestKey(const vtkParticlePieceRequestKey&) = delete;
  void operator=(const vtkParticlePieceRequestKey&) = delete;
};

#endif
