#include "VolumeOpticsPluginInitializer.h"

#include "vtkCallbackCommand.h"
#include "vtkCommand.h"
#include "vtkObject.h" // vtkGenericWarningMacro
#include "vtkNew.h"
#include "vtkPVPlugin.h"
#include "vtkPVPluginTracker.h"
#include "vtkPVPluginsInformation.h"
#include "vtkPVSessionBase.h"
#include "vtkProcessModule.h"
#include "vtkSIProxyDefinitionManager.h"
#include "vtkSMPluginManager.h"
#include "vtkSMProxyDefinitionManager.h"
#include "vtkSMProxyManager.h"
#include "vtkSMSession.h"
#include "vtkSMSessionProxyManager.h"

#include <cstring>

namespace
{
constexpr const char* PluginName = "VolumeOpticsPlugin";
// The definition a client with the plugin adds to its remote sessions.
constexpr const char* MarkerGroup = "volumeoptics_internal";
constexpr const char* MarkerName = "ClientHasVolumeOpticsPlugin";
constexpr const char* MarkerXML =
  "<ServerManagerConfiguration><ProxyGroup name=\"volumeoptics_internal\">"
  "<Proxy name=\"ClientHasVolumeOpticsPlugin\" class=\"vtkObject\"><Documentation>Recorded by "
  "VolumeOpticsPlugin: the client has loaded it.</Documentation></Proxy>"
  "</ProxyGroup></ServerManagerConfiguration>";
// One of the plugin's own definitions: present once a server registered them.
constexpr const char* RepresentationGroup = "representations";
constexpr const char* RepresentationName = "OpticalModelVolumeRepresentation";

bool IsServerProcess()
{
  const auto type = vtkProcessModule::GetProcessType();
  return type == vtkProcessModule::PROCESS_SERVER ||
    type == vtkProcessModule::PROCESS_DATA_SERVER ||
    type == vtkProcessModule::PROCESS_RENDER_SERVER;
}

/// Whether the session runs on other processes (a client connected to a server).
bool IsRemote(vtkSMSession* session)
{
  return session && (session->GetProcessRoles() & vtkPVSession::SERVERS) != vtkPVSession::SERVERS;
}

/// The client's proxy manager, if ParaView has made it.
vtkSMProxyManager* ProxyManager()
{
  return vtkSMProxyManager::IsInitialized() ? vtkSMProxyManager::GetProxyManager() : nullptr;
}

/// Whether the server of `session` has loaded this plugin (its plugin list).
bool ServerHasPlugin(vtkSMSession* session)
{
  vtkSMProxyManager* pm = ProxyManager();
  vtkPVPluginsInformation* info =
    pm && pm->GetPluginManager() ? pm->GetPluginManager()->GetRemoteInformation(session) : nullptr;
  for (unsigned int i = 0; info && i < info->GetNumberOfPlugins(); ++i)
  {
    if (info->GetPluginName(i) && std::strcmp(info->GetPluginName(i), PluginName) == 0 &&
      info->GetPluginLoaded(i))
    {
      return true;
    }
  }
  return false;
}

/// Client side: mark `session` (if remote) as having a client with the plugin.
void MarkRemoteSession(vtkSMSession* session)
{
  if (!IsRemote(session) || !session->GetSessionProxyManager())
  {
    return;
  }
  vtkSMProxyDefinitionManager* definitions =
    session->GetSessionProxyManager()->GetProxyDefinitionManager();
  if (!definitions)
  {
    return;
  }
  if (!definitions->HasDefinition(MarkerGroup, MarkerName))
  {
    definitions->LoadConfigurationXMLFromString(MarkerXML); // client and server
  }
  if (ServerHasPlugin(session) &&
    !definitions->HasDefinition(RepresentationGroup, RepresentationName))
  {
    vtkGenericWarningMacro(
      "VolumeOpticsPlugin was loaded on the server before the client, so the server did not "
      "register its proxies (\"Optical Model Volume\" and the VolumeOptics filters are "
      "unavailable in this session). Load it on the client first, then on the server: "
      "LoadPlugin(path, remote=False) then LoadPlugin(path, remote=True), after "
      "reconnecting (ParaView loads a plugin only once per server process).");
  }
}

/// The client's current session (the proxy manager's; the process module's active
/// session is set only while it processes a request).
vtkSMSession* ClientSession()
{
  return ProxyManager() ? ProxyManager()->GetActiveSession() : nullptr;
}

void OnConnectionCreated(vtkObject*, unsigned long, void*, void* sessionId)
{
  vtkProcessModule* pm = vtkProcessModule::GetProcessModule();
  const vtkIdType id = sessionId ? *static_cast<vtkIdType*>(sessionId) : 0;
  MarkRemoteSession(vtkSMSession::SafeDownCast(pm && id ? pm->GetSession(id) : nullptr));
}

/// Server side: gives the definitions' processing back after this plugin's XML was
/// skipped (an observer of the plugin tracker, removed once it has acted).
unsigned long RestoreObserver = 0;
void OnPluginRegistered(vtkObject* tracker, unsigned long, void* definitions, void* plugin)
{
  auto* registered = static_cast<vtkPVPlugin*>(plugin);
  if (!registered || !registered->GetPluginName() ||
    std::strcmp(registered->GetPluginName(), PluginName) != 0)
  {
    return;
  }
  static_cast<vtkSIProxyDefinitionManager*>(definitions)->EnableXMLProxyDefnitionUpdate(true);
  tracker->RemoveObserver(RestoreObserver);
}

void SkipDefinitionsOnServer(vtkSIProxyDefinitionManager* definitions)
{
  // vtkOutputWindow (not vtkLog): ParaView forwards a server's output-window messages
  // to the client, which is where the user looks.
  vtkGenericWarningMacro(
    "VolumeOpticsPlugin is loaded on this server, but the client has not loaded it: its "
    "proxies are not registered, so that the client (which would have to create the "
    "plugin's representation for every image data set and aborts on an unknown class) "
    "keeps working without \"Optical Model Volume\". Load the plugin on the client too, "
    "first: LoadPlugin(path, remote=False) then LoadPlugin(path, remote=True) in pvpython; "
    "in the GUI, Tools > Manage Plugins, Local Plugins before Remote Plugins.");
  // The tracker announces the plugin (RegisterEvent) after this initializer; the
  // definition manager's observer (priority 0) then skips its XML, and this one (lower
  // priority, called after it) turns the processing back on.
  definitions->EnableXMLProxyDefnitionUpdate(false);
  vtkNew<vtkCallbackCommand> restore;
  restore->SetCallback(&OnPluginRegistered);
  restore->SetClientData(definitions);
  RestoreObserver =
    vtkPVPluginTracker::GetInstance()->AddObserver(vtkCommand::RegisterEvent, restore, -1.0);
}
}

void VolumeOpticsPluginInitialize()
{
  vtkProcessModule* pm = vtkProcessModule::GetProcessModule();
  if (!pm)
  {
    return;
  }
  if (IsServerProcess())
  {
    auto* session = vtkPVSessionBase::SafeDownCast(pm->GetActiveSession());
    vtkSIProxyDefinitionManager* definitions =
      session ? session->GetProxyDefinitionManager() : nullptr;
    // No session: loaded at start-up (PV_PLUGIN_PATH), before any client; register.
    if (definitions && !definitions->HasDefinition(MarkerGroup, MarkerName))
    {
      SkipDefinitionsOnServer(definitions);
    }
    return;
  }
  if (vtkProcessModule::GetProcessType() != vtkProcessModule::PROCESS_CLIENT)
  {
    return; // pvbatch: every rank is its own server
  }
  // Remote sessions opened later (the GUI and pvpython connect after loading plugins).
  static bool observing = false;
  if (!observing)
  {
    observing = true;
    vtkNew<vtkCallbackCommand> onConnect;
    onConnect->SetCallback(&OnConnectionCreated);
    pm->AddObserver(vtkCommand::ConnectionCreatedEvent, onConnect);
  }
  MarkRemoteSession(ClientSession());
}
