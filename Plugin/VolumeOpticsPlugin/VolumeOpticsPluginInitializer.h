// Run by ParaView when VolumeOpticsPlugin is loaded (paraview_add_plugin INITIALIZERS).
#ifndef VolumeOpticsPluginInitializer_h
#define VolumeOpticsPluginInitializer_h

/**
 * Keeps a client without the plugin from aborting in client-server sessions.
 *
 * The plugin's classes must exist on the client as well as on the server: ParaView 5.11's
 * client creates every image-data display's "Optical Model Volume" subproxy locally and
 * aborts (vtkSIProxy::CreateVTKObjects) when the class is unknown. In client-server the
 * proxy definitions come from the server only, so a plugin loaded on the server alone
 * made the client abort as soon as image data was shown.
 *
 * - In a client (pvpython, the GUI) connected to a server, and in every remote session
 *   it connects to later, this records in the session's definitions that the client has
 *   the plugin (a marker definition, sent to the server).
 * - In a server process (pvserver, pvdataserver, pvrenderserver) loading the plugin for
 *   a client, the plugin's proxy definitions are registered only if that marker is
 *   there. Otherwise the server keeps the classes, registers no definitions (the client
 *   then sees no new representation and cannot abort) and logs a warning that says to
 *   load the plugin on the client first.
 * - A client loading the plugin after a server that skipped the definitions logs an
 *   error saying so (ParaView loads a plugin only once per process, so the server cannot
 *   be asked again in this session).
 * Built-in sessions, pvbatch and servers loading the plugin at start-up (PV_PLUGIN_PATH,
 * no client connected yet) register the definitions as any plugin does.
 */
void VolumeOpticsPluginInitialize();

#endif
