<ServerManagerConfiguration>
  <!-- ==================================================================== -->
  <ProxyGroup name="sources">
    <SourceProxy name="NBodySnapshotReader" class="vtkNBodySnapshotReader"
                 label="N-body Snapshot Reader">
      <Documentation short_help="GADGET / AREPO / SWIFT snapshot as a phase-space mesh.">
        Reads N-body snapshots (GADGET legacy format 1 and 2 with either header and byte
        order, GADGET-4/AREPO/SWIFT HDF5, multi-file) and builds the Lagrangian phase-space
        tessellation: 6 tetrahedra per Lagrangian cube with cell Density = m/|V| (code units,
        e.g. 1e10 Msun/h per (kpc/h)^3) and StreamParity, point Velocity (peculiar km/s) and
        ParticleID (output PhaseSpaceMesh), and the particles themselves (output Particles).
        Several snapshots make a time series whose time is the scale factor a. On several
        processes (pvserver or pvbatch under MPI) each process reads about 1/P of the
        particles and holds one slab of the Lagrangian grid: the tets of its own cells, with
        the next slab's first plane as ghost points (vtkGhostType) and the field array
        LagrangianBlock naming its cells. Bad input fails on every process with one message.
      </Documentation>
      <StringVectorProperty name="FileNameInfo" command="GetCurrentFileName"
                            information_only="1">
        <SimpleStringInformationHelper/>
      </StringVectorProperty>
      <StringVectorProperty name="FileNames" command="AddFileName"
                            clean_command="RemoveAllFileNames" repeat_command="1"
                            number_of_elements="0" animateable="0"
                            information_property="FileNameInfo" panel_visibility="never">
        <FileListDomain name="files"/>
        <Documentation>
          The snapshot files (for a multi-file snapshot, its first file "name.0"). Several
          files make a time series ordered by scale factor.
        </Documentation>
      </StringVectorProperty>
      <DoubleVectorProperty name="TimestepValues" repeatable="1" information_only="1">
        <TimeStepsInformationHelper/>
        <Documentation>The scale factors of the snapshots.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="ParticleType" command="SetParticleType" number_of_elements="1"
                         default_values="1">
        <IntRangeDomain name="range" min="0" max="5"/>
        <Documentation>
          GADGET particle type to read (PartType0..5). 1, the default, is the dark matter.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="LagrangianDimensions" command="SetLagrangianDimensions"
                         number_of_elements="3" default_values="0 0 0">
        <Documentation>
          Particles per axis of the initial (Lagrangian) grid. 0 0 0, the default, means a
          cubic grid n^3 from the particle count. Particle IDs must follow N-GenIC's rule
          ID - offset = (i*ny + j)*nz + k, the offset being the smallest ID.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="BuildMesh" command="SetBuildMesh" number_of_elements="1"
                         default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Off"/>
          <Entry value="1" text="On"/>
          <Entry value="2" text="Automatic"/>
        </EnumerationDomain>
        <Documentation>
          What output PhaseSpaceMesh is. On: the tetrahedral phase-space mesh (about 190 bytes
          per particle). Off: the Lagrangian particle piece, the particles of this process's
          slab of the Lagrangian grid and its ghost plane as points without cells (about 33
          bytes per particle), with the same point and field data; the Phase Space Volume
          representation, the Phase Space Column Density mass map and the Phase Space
          Reference Render make the tetrahedra themselves (Lagrangian boxes, the same
          images). Automatic, the default: the particle piece as long as only those consumers
          read the output; when any other filter (Threshold, Calculator, a Python filter,
          Fetch) reads it, the reader executes again and makes the tets, which the Phase Space
          consumers then use too; once that filter is deleted, the next update gives the
          particle piece again. Displays other than Phase Space Volume (Surface, Wireframe,
          Spreadsheet) and writers ask for nothing: set On to see or write the tets there.
          Scripts may set 0 or 1 as before. The Particles output is the same in every mode.
        </Documentation>
      </IntVectorProperty>
      <OutputPort name="PhaseSpaceMesh" index="0"/>
      <OutputPort name="Particles" index="1"/>
      <Hints>
        <!-- Show() makes a Phase Space Volume display straight away: a Surface display
             first would ask for cells and make BuildMesh Automatic build the tets. -->
        <RepresentationType view="RenderView" type="Phase Space Volume" port="0"/>
        <ReaderFactory extensions="hdf5 h5 0"
                       file_description="N-body snapshot, HDF5 (GADGET-4, AREPO, SWIFT)"/>
        <ReaderFactory filename_patterns="snapshot_* snap_* ics_* *.gadget *.g2 *.g4"
                       file_description="N-body snapshot, GADGET binary"/>
      </Hints>
    </SourceProxy>

    <SourceProxy name="ZeldovichSource" class="vtkZeldovichSource"
                 label="Zel'dovich Source">
      <Documentation short_help="A Zel'dovich-approximation cosmic web as a phase-space mesh.">
        Particles on a Lagrangian grid displaced by a Gaussian random field with a flat-LCDM
        linear power spectrum (Eisenstein and Hu 1998), normalised to sigma8 and grown with
        the linear growth factor; or a single plane-wave pancake whose multi-stream density is
        known exactly. Same outputs as the snapshot reader, also on several processes (each
        generates the whole field and keeps its slab of the Lagrangian grid). GADGET units:
        kpc/h, 1e10 Msun/h, km/s.
      </Documentation>
      <IntVectorProperty name="Mode" command="SetMode" number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Cosmic Web"/>
          <Entry value="1" text="Pancake"/>
        </EnumerationDomain>
        <Documentation>Gaussian random field (Cosmic Web) or the plane-wave Pancake.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="GridSize" command="SetGridSize" number_of_elements="1"
                         default_values="64">
        <IntRangeDomain name="range" min="2" max="1024"/>
        <Documentation>Particles per axis: GridSize^3 particles, 6 GridSize^3 tetrahedra.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="BoxSize" command="SetBoxSize" number_of_elements="1"
                            default_values="100000">
        <Documentation>Comoving box edge in kpc/h.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="Seed" command="SetSeed" number_of_elements="1" default_values="42">
        <Documentation>Random seed of the Gaussian field; the same seed gives the same particles on any machine.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="Redshift" command="SetRedshift" number_of_elements="1"
                            default_values="0">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>Output redshift (Cosmic Web).</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="Sigma8" command="SetSigma8" number_of_elements="1"
                            default_values="0.8">
        <Documentation>Amplitude of the linear power spectrum at z = 0 (rms in 8 Mpc/h spheres).</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="SpectralIndex" command="SetSpectralIndex"
                            number_of_elements="1" default_values="0.96">
        <Documentation>Primordial spectral index n_s.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="OmegaMatter" command="SetOmegaMatter" number_of_elements="1"
                            default_values="0.3">
        <Documentation>Matter density parameter; the universe is flat, Omega_Lambda = 1 - Omega_m.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="OmegaBaryon" command="SetOmegaBaryon" number_of_elements="1"
                            default_values="0.045">
        <Documentation>Baryon density parameter; shapes the transfer function only.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="HubbleParam" command="SetHubbleParam" number_of_elements="1"
                            default_values="0.7">
        <Documentation>Dimensionless Hubble parameter h.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="PancakeAmplitude" command="SetPancakeAmplitude"
                            number_of_elements="1" default_values="2">
        <Documentation>Pancake mode: growth relative to shell crossing (1); three streams above 1.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="BuildMesh" command="SetBuildMesh" number_of_elements="1"
                         default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Off"/>
          <Entry value="1" text="On"/>
          <Entry value="2" text="Automatic"/>
        </EnumerationDomain>
        <Documentation>
          What output PhaseSpaceMesh is. On: the tetrahedral phase-space mesh (about 190 bytes
          per particle). Off: the Lagrangian particle piece, the particles of this process's
          slab of the Lagrangian grid and its ghost plane as points without cells (about 33
          bytes per particle), with the same point and field data; the Phase Space Volume
          representation, the Phase Space Column Density mass map and the Phase Space
          Reference Render make the tetrahedra themselves (Lagrangian boxes, the same
          images). Automatic, the default: the particle piece as long as only those consumers
          read the output; when any other filter (Threshold, Calculator, a Python filter,
          Fetch) reads it, the source executes again and makes the tets, which the Phase Space
          consumers then use too; once that filter is deleted, the next update gives the
          particle piece again. Displays other than Phase Space Volume (Surface, Wireframe,
          Spreadsheet) and writers ask for nothing: set On to see or write the tets there.
          Scripts may set 0 or 1 as before. The Particles output is the same in every mode.
        </Documentation>
      </IntVectorProperty>
      <OutputPort name="PhaseSpaceMesh" index="0"/>
      <OutputPort name="Particles" index="1"/>
      <Hints>
        <!-- As the reader's: Show() makes a Phase Space Volume display, which takes the
             particle piece of BuildMesh Automatic. -->
        <RepresentationType view="RenderView" type="Phase Space Volume" port="0"/>
      </Hints>
    </SourceProxy>
  </ProxyGroup>

  <!-- ==================================================================== -->
  <ProxyGroup name="writers">
    <WriterProxy name="NBodySnapshotWriter" class="vtkNBodySnapshotWriter"
                 label="N-body Snapshot (DarkSheet)">
      <Documentation short_help="Writes particles as a GADGET snapshot.">
        Writes the particles of a DarkSheet mesh or particle output as a GADGET-4 HDF5 or a
        legacy format-2 snapshot that DarkSheet and yt read back.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <DataTypeDomain name="input_type">
          <DataType value="vtkPointSet"/>
        </DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" optional="0"/>
      </InputProperty>
      <StringVectorProperty name="FileName" command="SetFileName" number_of_elements="1">
        <Documentation>Output file.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="Format" command="SetFormat" number_of_elements="1"
                         default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="GADGET format 2 (GADGET-2 header)"/>
          <Entry value="1" text="GADGET format 2 (GADGET-4 header)"/>
          <Entry value="2" text="GADGET-4 HDF5"/>
        </EnumerationDomain>
        <Documentation>File format.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ParticleType" command="SetParticleType" number_of_elements="1"
                         default_values="1">
        <IntRangeDomain name="range" min="0" max="5"/>
        <Documentation>Particle type the particles are written as.</Documentation>
      </IntVectorProperty>
      <Hints>
        <WriterFactory extensions="hdf5 gadget" file_description="N-body snapshot (DarkSheet)"/>
      </Hints>
    </WriterProxy>
  </ProxyGroup>
  <!-- ==================================================================== -->
  <ProxyGroup name="filters">
    <SourceProxy name="PhaseSpaceReferenceRender" class="vtkPhaseSpaceReferenceRenderer"
                 label="Phase Space Reference Render">
      <Documentation short_help="Exact CPU volume rendering or mass map of a phase-space mesh.">
        Renders a tetrahedral mesh with constant density per cell (tets may overlap: the
        multi-stream density is their sum) exactly, with no sampling: every ray/tet entry and
        exit event, sorted, gives the piecewise-constant density and the emission-absorption
        integral is exact per interval. Output: an image with float RGBA (premultiplied) and
        ColumnDensity (code mass per length^2). In Column Density mode with a parallel camera
        every pixel holds the exact mass in its column divided by the pixel area (field data
        PixelArea), so the image sums to the mass in view. Slow but exact: the oracle the GPU
        mapper is judged against. The input may also be a reader's or the Zel'dovich source's
        Lagrangian particle piece (BuildMesh off: points without cells): its slab's cells are
        cut into Lagrangian boxes whose tets are the tet mesh's, so the image is the tet
        mesh's.

        In parallel (pvserver, pvbatch on several ranks) every rank renders its own piece's
        tets (a particle piece's: its own slab's, nothing moves between ranks) and, in
        Column Density mode, the images are summed onto rank 0, equal to the single-rank
        image to float rounding; each tet must be on exactly one rank (the reader's pieces,
        or Redistribute DataSet with "Assign to one region": "Assign to all
        regions" puts boundary tets on several ranks unmarked, and rank 0 warns that they
        are counted more than once). The image lives on rank 0 only, as with Integrate
        Variables; the other ranks hold an empty image (servermanager.Fetch(filter, 0) gets
        it). Emission-Absorption is not a sum,
        so it needs the whole mesh on one rank; for a mesh spread over ranks it is an error
        on every rank: show the mesh as Phase Space Volume instead, which composites
        across ranks. An error on any rank is reported by every rank, with empty outputs.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups"><Group name="sources"/><Group name="filters"/></ProxyGroupDomain>
        <DataTypeDomain name="input_type"><DataType value="vtkUnstructuredGrid"/></DataTypeDomain>
        <Documentation>A tetrahedral mesh with a cell Density array, or a Lagrangian
        particle piece (BuildMesh off).</Documentation>
      </InputProperty>
      <StringVectorProperty name="DensityArrayName" command="SetDensityArrayName"
                            number_of_elements="1" default_values="Density">
        <Documentation>Cell array holding the density.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="ImageSize" command="SetImageSize" number_of_elements="2"
                         default_values="512 512">
        <Documentation>Output image size in pixels.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Mode" command="SetMode" number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Emission-Absorption"/>
          <Entry value="1" text="Column Density"/>
        </EnumerationDomain>
        <Documentation>Volume rendering, or the column density (mass map).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="DensityScale" command="SetScalarScale" number_of_elements="1"
                         default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Linear"/>
          <Entry value="1" text="Log10"/>
        </EnumerationDomain>
        <Documentation>
          Transfer functions on the density or on log10 of it. With Log10 the colour and
          opacity maps' nodes are densities, as ParaView's colour-map editor places them,
          and both maps are interpolated on a log10 axis (as with the editor's Log Scale on,
          which also makes its legend match); see TransferFunctionNodesAreDensities.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="TransferFunctionNodesAreDensities"
                         command="SetTransferFunctionNodesAreDensities" number_of_elements="1"
                         default_values="1" panel_visibility="advanced">
        <BooleanDomain name="bool"/>
        <Documentation>
          On (the default): under Log10 the maps' nodes are densities, whatever their Log
          Scale. Off: VTK's convention of DarkSheet's mappers, where the nodes of a map not
          in Log Scale are log10 values.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="CameraPosition" command="SetCameraPosition"
                            number_of_elements="3" default_values="0 0 1">
        <Documentation>Camera position (vtkCamera meaning).</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="CameraFocalPoint" command="SetCameraFocalPoint"
                            number_of_elements="3" default_values="0 0 0">
        <Documentation>Camera focal point.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="CameraViewUp" command="SetCameraViewUp"
                            number_of_elements="3" default_values="0 1 0">
        <Documentation>Camera view-up direction.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="CameraViewAngle" command="SetCameraViewAngle"
                            number_of_elements="1" default_values="30">
        <Documentation>Full vertical view angle in degrees (perspective).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="CameraParallelProjection" command="SetCameraParallelProjection"
                         number_of_elements="1" default_values="0">
        <BooleanDomain name="bool"/>
        <Documentation>Parallel (orthographic) projection.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="CameraParallelScale" command="SetCameraParallelScale"
                            number_of_elements="1" default_values="1">
        <Documentation>Half the image height in world units (parallel projection).</Documentation>
      </DoubleVectorProperty>
      <ProxyProperty name="ColorTransferFunction" command="SetColorTransferFunction">
        <ProxyGroupDomain name="groups"><Group name="lookup_tables"/></ProxyGroupDomain>
        <Documentation>Colour map (e.g. GetColorTransferFunction('Density')).</Documentation>
      </ProxyProperty>
      <ProxyProperty name="ScalarOpacityFunction" command="SetScalarOpacityFunction">
        <ProxyGroupDomain name="groups"><Group name="piecewise_functions"/></ProxyGroupDomain>
        <Documentation>Opacity map (e.g. GetOpacityTransferFunction('Density')).</Documentation>
      </ProxyProperty>
      <DoubleVectorProperty name="ScalarOpacityUnitDistance"
                            command="SetScalarOpacityUnitDistance" number_of_elements="1"
                            default_values="1">
        <Documentation>Thickness over which the opacity map's opacity is reached.</Documentation>
      </DoubleVectorProperty>
    </SourceProxy>
    <!-- paraview.simple names a proxy's function after its label with everything but
         letters, digits and _ removed: this label gives PhaseSpaceColumnDensity(...), the
         name the README uses. "(GPU)" in the label made it PhaseSpaceColumnDensityGPU. -->
    <SourceProxy name="PhaseSpaceColumnDensity" class="vtkPhaseSpaceColumnDensity"
                 label="Phase Space Column Density">
      <Documentation short_help="Mass map of a phase-space mesh as float image data, on the GPU.">
        Projects a tetrahedral mesh with a cell Density (overlapping tets add up) along
        ViewDirection with a parallel view fitted to its bounds and outputs an image whose
        ColumnDensity holds, per pixel, the exact mass in its column divided by the pixel area
        (field data PixelArea, MassInView), e.g. for lensing or surface-density maps. Runs on
        DarkSheet's GPU engine in an offscreen OpenGL 4.3 context of its own (headless EGL
        on a rank where no X display answers, such as a compute node). The input may
        also be a reader's or the Zel'dovich source's Lagrangian particle piece (BuildMesh
        off: points without cells, 33 instead of 190 bytes per particle): its slab's cells
        are cut into Lagrangian boxes whose tets, built on the GPU, are the tet mesh's, so
        the map is the tet mesh's.

        In parallel (pvserver, pvbatch on several ranks) the view is fitted to the bounds of
        all ranks' pieces together, every rank deposits its own piece's tets (a particle
        piece's: its own slab's, nothing moves between ranks) and the images are summed
        onto rank 0: the mass in view and the image equal the single-rank run's to
        float rounding. Each tet must be on exactly one rank (the reader's pieces, or
        Redistribute DataSet with "Assign to one region": "Assign to all regions" puts
        boundary tets on several ranks unmarked, and rank 0 warns that they are counted more
        than once); ghost cells are skipped. The image lives on rank 0 only, as with
        Integrate Variables; the other ranks hold an empty image on the same grid with the
        same field data (MassInView of the whole map), and servermanager.Fetch(filter, 0)
        gets it. An error on any rank is reported by every rank, with empty outputs.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups"><Group name="sources"/><Group name="filters"/></ProxyGroupDomain>
        <DataTypeDomain name="input_type"><DataType value="vtkUnstructuredGrid"/></DataTypeDomain>
        <Documentation>A tetrahedral mesh with a cell Density array, or a Lagrangian
        particle piece (BuildMesh off).</Documentation>
      </InputProperty>
      <DoubleVectorProperty name="ViewDirection" command="SetViewDirection"
                            number_of_elements="3" default_values="0 0 -1">
        <Documentation>Line of sight: the direction the rays travel.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="ViewUp" command="SetViewUp" number_of_elements="3"
                            default_values="0 1 0">
        <Documentation>Up direction of the image.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="Resolution" command="SetResolution" number_of_elements="2"
                         default_values="512 512">
        <Documentation>Image size in pixels (square pixels; the mesh is fitted inside).</Documentation>
      </IntVectorProperty>
      <StringVectorProperty name="DensityArrayName" command="SetDensityArrayName"
                            number_of_elements="1" default_values="Density">
        <Documentation>Cell array holding the density.</Documentation>
      </StringVectorProperty>
    </SourceProxy>
  </ProxyGroup>

  <!-- ==================================================================== -->
  <ProxyGroup name="representations">
    <RepresentationProxy name="PhaseSpaceVolumeRepresentation"
                         class="vtkPhaseSpaceVolumeRepresentation"
                         processes="client|renderserver|dataserver"
                         base_proxygroup="representations"
                         base_proxyname="UnstructuredGridVolumeRepresentation">
      <Documentation>
        The unstructured-grid volume representation with DarkSheet's phase-space mapper:
        overlapping tetrahedra are composited with their summed (multi-stream) density,
        exactly for the K nearest events per pixel and through a mass-conserving voxel grid
        beyond.
      </Documentation>
      <IntVectorProperty name="KBufferSize" label="K (k-buffer events)" command="SetK"
                         number_of_elements="1" default_values="16">
        <IntRangeDomain name="range" min="1" max="256"/>
        <Documentation>
          Events (tet entries and exits) kept exactly per pixel, nearest first. Events
          beyond go into the voxel grid, which conserves mass but averages the density
          within a slice. More is more exact and needs W x H x K x 8 bytes of GPU memory.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="InteractiveKBufferSize" label="Interactive K"
                         command="SetInteractiveK" number_of_elements="1" default_values="4"
                         panel_visibility="advanced">
        <IntRangeDomain name="range" min="1" max="256"/>
        <Documentation>K used while interacting (camera moves); still renders use K.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="InteractiveGridSlices" label="Interactive Grid Slices"
                         command="SetInteractiveGridSlices" number_of_elements="1"
                         default_values="16" panel_visibility="advanced">
        <IntRangeDomain name="range" min="1" max="512"/>
        <Documentation>Voxel-grid slices used while interacting.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="InteractiveLodPixelError" label="Interactive LOD Pixel Error"
                            command="SetInteractiveLodPixelError" number_of_elements="1"
                            default_values="8" panel_visibility="advanced">
        <Documentation>
          While interacting, each block of the Lagrangian grid (an octree from 16^3 cells
          down to 2^3) is drawn at the coarsest stride (every 2^l-th particle) whose cells
          project to at most this many pixels. 0 keeps full resolution. For inputs without
          cells (BuildMesh off: Lagrangian boxes) both engines do the same in each box's
          octree (a box of a power-of-two Lagrangian Box Edge coarsens furthest).
        </Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="InteractiveImageReduction" label="Interactive Image Reduction"
                         command="SetInteractiveImageReduction" number_of_elements="1"
                         default_values="0" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="16"/>
        <Documentation>
          While interacting, render at 1/r of the view's resolution per axis and magnify
          (bilinear). 0: automatic, following the previous interactive frames' GPU time so
          that frames keep up with the interactive update rate: r grows up to 8, then the
          level of detail coarsens (up to Maximum Interactive LOD Pixel Error); still
          renders are always full resolution.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="MaximumInteractiveLodPixelError"
                            label="Maximum Interactive LOD Pixel Error"
                            command="SetMaximumInteractiveLodPixelError" number_of_elements="1"
                            default_values="256" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1024"/>
        <Documentation>
          With the automatic Interactive Image Reduction: how coarse (in window pixels per
          Lagrangian cell) the level of detail of interactive frames may become when the
          largest reduction alone does not keep up with the interactive update rate.
        </Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="LodPixelError" label="Still LOD Pixel Error"
                            command="SetLodPixelError" number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <Documentation>The same for still renders; 0 (default) is full resolution.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="MemoryBudgetMiB" label="GPU Memory Budget (MiB)"
                         command="SetMemoryBudgetMiB" number_of_elements="1"
                         default_values="512" panel_visibility="advanced">
        <Documentation>
          Most GPU memory the engine holds (the particles, the k-buffer and voxel grid, the
          tets set up for the ray passes); larger views are rendered tile by tile, with the
          same result. Room the view leaves keeps more of the set-up tets between the
          passes, which saves setting them up again.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="GridSlices" label="Voxel Grid Slices" command="SetGridSlices"
                         number_of_elements="1" default_values="64">
        <IntRangeDomain name="range" min="1" max="512"/>
        <Documentation>
          Depth slices of the overflow voxel grid behind the k-buffer, placed where each
          pixel's mass lies (halos, caustics). More slices average less: against the exact
          reference at z = 1, 64 give about 45 dB on a 64^3 run and 36 dB on 256^3, 192
          give 40 dB on 256^3; each slice takes about W x H x 25 bytes of GPU memory (its five sums, its end and its
          share of the ends' search keys).
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Engine" label="Engine" command="SetEngine"
                         number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Automatic"/>
          <Entry value="1" text="GPU"/>
          <Entry value="2" text="CPU Exact"/>
        </EnumerationDomain>
        <Documentation>
          Which engine draws the volume. GPU: the k-buffer engine on OpenGL 4.3 (K-Buffer
          Size and Voxel Grid Slices apply). CPU Exact: DarkSheet's exact CPU renderer on
          all cores, composited into the view like the GPU image (same camera, transfer
          function, opaque geometry, mode, interactive image reduction and level of detail;
          exact at any depth complexity). Automatic (the default)
          takes CPU Exact where OpenGL is a software rasterizer (llvmpipe, softpipe, swrast,
          OSMesa: the GPU engine emulated on the CPU is slower there) or lacks what the GPU
          engine needs, else GPU, and logs which it chose.
        </Documentation>
      </IntVectorProperty>
      <StringVectorProperty name="EngineInUse" command="GetEngineInUse"
                            information_only="1" number_of_elements="1">
        <Documentation>
          The engine the last render used: "GPU" or "CPU exact" (what Automatic chose).
        </Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="ClipToBrick" label="Clip To Brick" command="SetClipToBrick"
                         number_of_elements="1" default_values="1"
                         panel_visibility="never">
        <BooleanDomain name="bool"/>
        <Documentation>
          On several ranks (pvserver, pvbatch under mpiexec) each rank integrates only the
          part of the rays inside its brick of ParaView's ordered-compositing cuts, so IceT's
          front-to-back compositing of the ranks' images equals the one-process image. Off
          draws every rank's tets whole, which counts the tets held by several ranks more
          than once: only for checking that the clip matters (the tests' negative control).
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="LagrangianBoxEdge" command="SetLagrangianBoxEdge"
                         number_of_elements="1" default_values="0" panel_visibility="never">
        <IntRangeDomain name="range" min="0" max="1024"/>
        <Documentation>
          For inputs without cells (a reader or source with BuildMesh off): the edge, in
          Lagrangian cells, of the boxes the representation cuts the particles into and
          moves to the ranks whose bricks they meet. 0 (the default) chooses it from the
          grid and the rank count. A debugging and benchmarking setting.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="TetPiecesAsBoxes" command="SetTetPiecesAsBoxes"
                         number_of_elements="1" default_values="1" panel_visibility="never">
        <BooleanDomain name="bool"/>
        <Documentation>
          On several ranks: the tets of DarkSheet's reader or Zel'dovich source (BuildMesh
          on), shown directly and coloured by their Density, are drawn through the
          Lagrangian box path from the particles they are made of (the same tets, moved as
          boxes; no second copy of the tets per rank; level of detail). Off lets ParaView
          redistribute the tets instead, as it does for any other mesh. A debugging and
          benchmarking setting.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="PhaseSpaceMode" label="Mode" command="SetMode"
                         number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Emission-Absorption"/>
          <Entry value="1" text="Column Density"/>
        </EnumerationDomain>
        <Documentation>
          Emission-absorption volume rendering, or the projected (column) density.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="DensityScale" label="Density Scale" command="SetScalarScale"
                         number_of_elements="1" default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Linear"/>
          <Entry value="1" text="Log10"/>
        </EnumerationDomain>
        <Documentation>
          Whether the colour-map editor's transfer functions apply to the density or to
          log10 of the density (the default, which shows sheets, filaments and halos alike).
          The maps' nodes are densities either way, as the editor places them; Log10
          interpolates both maps on a log10 axis, as the editor's Log Scale does, even where
          it is off (turn it on so that the legend shows the same axis).
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="TransferFunctionMode" label="Transfer Function"
                         command="SetUsePresetTransferFunction" number_of_elements="1"
                         default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="1" text="DarkSheet Cosmic Web (automatic)"/>
          <Entry value="0" text="Color Map Editor"/>
        </EnumerationDomain>
        <Documentation>
          DarkSheet Cosmic Web (the default) places a ramp on log10 density around the
          snapshot's mean density that shows voids clear, sheets purple, filaments orange
          and halo cores white, whatever the snapshot's units, so the first image shows its
          caustics; it draws the density even when the display colours by nothing (what
          Show() of a particle piece, BuildMesh off or Automatic, starts with: the piece has
          no cells). Color Map Editor uses ParaView's colour and opacity maps of the
          coloured array instead. For a particle piece the colour-array list offers Density
          once the display has updated (the representation's own tets, with their range);
          from Python, view.Update() before ColorBy(display, ("CELLS", "Density")).
        </Documentation>
      </IntVectorProperty>
    </RepresentationProxy>

    <Extension name="UnstructuredGridRepresentation">
      <Documentation>Adds the "Phase Space Volume" representation type.</Documentation>
      <RepresentationType subproxy="PhaseSpaceVolumeRepresentation" text="Phase Space Volume"/>
      <SubProxy>
        <Proxy name="PhaseSpaceVolumeRepresentation" proxygroup="representations"
               proxyname="PhaseSpaceVolumeRepresentation"/>
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input"/>
          <Exception name="Visibility"/>
          <Exception name="Representation"/>
          <Exception name="SelectMapper"/>
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="Phase Space Volume">
            <Property name="Engine"/>
            <Property name="EngineInUse"/>
            <Property name="ClipToBrick"/>
            <Property name="LagrangianBoxEdge"/>
            <Property name="TetPiecesAsBoxes"/>
            <Property name="KBufferSize"/>
            <Property name="GridSlices"/>
            <Property name="InteractiveKBufferSize"/>
            <Property name="InteractiveGridSlices"/>
            <Property name="InteractiveLodPixelError"/>
            <Property name="InteractiveImageReduction"/>
            <Property name="MaximumInteractiveLodPixelError"/>
            <Property name="LodPixelError"/>
            <Property name="MemoryBudgetMiB"/>
            <Property name="PhaseSpaceMode"/>
            <Property name="TransferFunctionMode"/>
            <Property name="DensityScale"/>
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>
