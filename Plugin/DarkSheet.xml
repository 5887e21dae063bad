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
        Several snapshots make a time series whose time is the scale factor a.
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
                         default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>
          Build the tetrahedral phase-space mesh (output PhaseSpaceMesh). Off gives only the
          particles, which is faster and needs less memory.
        </Documentation>
      </IntVectorProperty>
      <OutputPort name="PhaseSpaceMesh" index="0"/>
      <OutputPort name="Particles" index="1"/>
      <Hints>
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
        known exactly. Same outputs as the snapshot reader. GADGET units: kpc/h, 1e10 Msun/h,
        km/s.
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
      <OutputPort name="PhaseSpaceMesh" index="0"/>
      <OutputPort name="Particles" index="1"/>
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
</ServerManagerConfiguration>
