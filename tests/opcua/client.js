// An independent OPC UA client (node-opcua) for contactroll's twin tests.
// Usage: node client.js SPEC.json — SPEC has the common fields (url, cert, key, pki,
// serverCert, applicationUri) and `sessions`: {name: {user, password, security, policy,
// steps}}, run one after the other. Prints one JSON line: {name: {"connected": bool,
// "error": "...", "steps": [{op, node, status, value}, ...]}}. Ops: write, read, waitFor,
// trace.
"use strict";
const fs = require("fs");
const {
  OPCUAClient, MessageSecurityMode, SecurityPolicy, AttributeIds, DataType, UserTokenType,
} = require("node-opcua-client");
const { OPCUACertificateManager } = require("node-opcua-certificate-manager");

async function main() {
  const common = JSON.parse(fs.readFileSync(process.argv[2], "utf8"));
  const manager = new OPCUACertificateManager({
    rootFolder: common.pki, automaticallyAcceptUnknownCertificate: false,
  });
  await manager.initialize();
  if (common.serverCert) await manager.trustCertificate(fs.readFileSync(common.serverCert));
  const results = {};
  for (const [name, session] of Object.entries(common.sessions)) {
    results[name] = await run({ ...common, ...session }, manager);
  }
  process.stdout.write(JSON.stringify(results) + "\n");
}

async function run(spec, manager) {
  const out = { connected: false, steps: [] };
  const secure = spec.security !== "None";
  const client = OPCUAClient.create({
    applicationName: "contactroll-node-test",
    applicationUri: spec.applicationUri,
    securityMode: secure ? MessageSecurityMode.SignAndEncrypt : MessageSecurityMode.None,
    securityPolicy: secure ? SecurityPolicy[spec.policy || "Basic256Sha256"] : SecurityPolicy.None,
    certificateFile: spec.cert,
    privateKeyFile: spec.key,
    clientCertificateManager: manager,
    endpointMustExist: false,
    connectionStrategy: { maxRetry: 0, initialDelay: 100, maxDelay: 200 },
    requestedSessionTimeout: 30000,
  });
  if (spec.forgeNoneEndpoint) {
    // An attacker's client: pretend the server offered a None endpoint, so node-opcua goes
    // on to CreateSession on the unsecured channel (it refuses to by itself otherwise).
    client.__resolveEndPoint = function forged() {
      const real = (this._serverEndpoints || [])[0];
      if (!real) return false;
      this.endpoint = Object.assign(Object.create(Object.getPrototypeOf(real)), real, {
        securityMode: MessageSecurityMode.None, securityPolicyUri: SecurityPolicy.None,
        serverCertificate: real.serverCertificate,
      });
      return true;
    };
  }
  let session;
  try {
    await client.connect(spec.url);
    const identity = spec.user
      ? { type: UserTokenType.UserName, userName: spec.user, password: spec.password }
      : { type: UserTokenType.Anonymous };
    session = await client.createSession(identity);
    out.connected = true;
    const ns = (await session.readNamespaceArray()).indexOf("urn:contactroll");
    const id = (node) => `ns=${ns};s=ContactRollDrive.${node}`;
    for (const step of spec.steps || []) {
      const r = { op: step.op, node: step.node };
      if (step.op === "write") {
        const type = step.type === "Boolean" ? DataType.Boolean : DataType.Double;
        const status = await session.write({
          nodeId: id(step.node), attributeId: AttributeIds.Value,
          value: { value: { dataType: type, value: step.value } },
        });
        r.status = status.name;
      } else if (step.op === "read") {
        const dv = await session.read({ nodeId: id(step.node), attributeId: AttributeIds.Value });
        r.status = dv.statusCode.name;
        r.value = dv.value.value;
      } else if (step.op === "waitFor") {
        // Poll until |value - target| <= tol or the timeout: the time it took is `after_s`.
        const started = Date.now();
        for (;;) {
          const dv = await session.read({ nodeId: id(step.node), attributeId: AttributeIds.Value });
          r.value = dv.value.value;
          if (Math.abs(r.value - step.value) <= step.tol) { r.status = "Good"; break; }
          if (Date.now() - started > step.timeout * 1000) { r.status = "Timeout"; break; }
          await new Promise((res) => setTimeout(res, 20));
        }
        r.after_s = (Date.now() - started) / 1000;
      } else if (step.op === "trace") {
        // Read `node` with SimulatedTime (one request, one snapshot of the twin) every 20 ms
        // for `seconds`: r.points = [[t, value], ...] in simulated time.
        const started = Date.now();
        r.points = [];
        while (Date.now() - started < step.seconds * 1000) {
          const dvs = await session.read([
            { nodeId: id("SimulatedTime"), attributeId: AttributeIds.Value },
            { nodeId: id(step.node), attributeId: AttributeIds.Value },
          ]);
          r.points.push([dvs[0].value.value, dvs[1].value.value]);
          await new Promise((res) => setTimeout(res, 20));
        }
        r.status = "Good";
      }
      out.steps.push(r);
    }
  } catch (err) {
    out.error = String(err && err.message ? err.message : err).split("\n")[0];
  } finally {
    try { if (session) await session.close(); } catch (e) { /* closing after a refusal */ }
    try { await client.disconnect(); } catch (e) { /* idem */ }
  }
  return out;
}

main().then(() => process.exit(0), (err) => {
  process.stdout.write(JSON.stringify({ error: String(err) }) + "\n");
  process.exit(0);
});
