"""IceSSL on a component's cross-host adapter: laser3d serves Laser3DExt over "ssl" with a
certificate from the project's authority (tools/rc certs). A client with a certificate from the same
authority gets data; one without a certificate, one from another authority and a plain-TCP client
are refused, and the component keeps serving."""
import os
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import rcharness as h  # noqa: E402

import Ice  # noqa: E402

h.load_slice()
import rc  # noqa: E402

CERTS = os.path.join(h.ROOT, "tools", "certs", "rc-certs")


def ssl_client(certdir, cert=None, cas="ca.pem"):
    init = Ice.InitializationData()
    p = Ice.createProperties()
    p.setProperty("Ice.Plugin.IceSSL", "IceSSL:createIceSSL")
    p.setProperty("IceSSL.DefaultDir", certdir)
    p.setProperty("IceSSL.CAs", cas)
    p.setProperty("IceSSL.VerifyPeer", "2")
    p.setProperty("Ice.RetryIntervals", "-1")
    p.setProperty("Ice.MessageSizeMax", "65536")
    if cert:
        p.setProperty("IceSSL.CertFile", cert + ".pem")
        p.setProperty("IceSSL.KeyFile", cert + ".key")
    init.properties = p
    return Ice.initialize(init)


class Ssl(unittest.TestCase):
    def test_only_certified_peers_reach_the_component(self):
        with h.Stack() as s:
            certs = os.path.join(s.dir, "ssl")
            rogue = os.path.join(s.dir, "rogue")
            subprocess.run([CERTS, certs, "board", "desktop"], check=True, stdout=subprocess.DEVNULL)
            subprocess.run([CERTS, rogue, "intruder"], check=True, stdout=subprocess.DEVNULL)
            self.assertEqual(os.stat(os.path.join(certs, "board.key")).st_mode & 0o077, 0)
            port = h.free_ports(1)[0]
            ssl_ep = "ssl -h 127.0.0.1 -p %d -t 3000" % port
            s.start_rcnode()
            s.start_simulator()
            argv = s.laser3d_argv(["--Include=rigs/nodding.conf,ssl.conf", "--IceSSL.DefaultDir=" + certs,
                                   "--IceSSL.CertFile=board.pem", "--IceSSL.KeyFile=board.key",
                                   "--Laser3DExt.Endpoints=" + ssl_ep])
            s.procs["laser3d"] = h.Proc("laser3d", argv, os.path.join(s.dir, "laser3d.log"))
            text = "laser3dext:" + ssl_ep

            ic = ssl_client(certs, "desktop")
            try:
                ext = rc.Laser3DExtPrx.uncheckedCast(ic.stringToProxy(text))
                def ready():
                    try:
                        return ext.getStatus().hardwareOk
                    except Ice.LocalException:
                        self.assertTrue(s.procs["laser3d"].alive(), s.procs["laser3d"].text()[-2000:])
                        return False
                s.wait_for(ready, 20, "laser3d over ssl")
                info = ext.getInfo()
                self.assertEqual(info.beams, 1081)
                self.assertEqual(ext.ice_getConnection().type(), "ssl")
            finally:
                ic.destroy()

            def refused(ic, proxy_text):
                try:
                    rc.Laser3DExtPrx.uncheckedCast(ic.stringToProxy(proxy_text)).getInfo()
                    return False
                except Ice.LocalException:
                    return True
                finally:
                    ic.destroy()

            self.assertTrue(refused(ssl_client(certs, None), text), "a client without a certificate got in")
            self.assertTrue(refused(ssl_client(rogue, "intruder"), text), "another authority's certificate got in")
            # The intruder trusting our authority still has no certificate from it.
            self.assertTrue(refused(ssl_client(certs, None, cas=os.path.join(certs, "ca.pem")), text))
            self.assertTrue(refused(h.communicator(), "laser3dext:tcp -h 127.0.0.1 -p %d -t 3000" % port),
                            "plain TCP reached an ssl adapter")
            # Still serving its certified client, and alive.
            ic = ssl_client(certs, "desktop")
            try:
                self.assertEqual(rc.Laser3DExtPrx.uncheckedCast(ic.stringToProxy(text)).getInfo().beams, 1081)
            finally:
                ic.destroy()
            self.assertTrue(s.procs["laser3d"].alive())


if __name__ == "__main__":
    unittest.main()
